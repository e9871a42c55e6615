"""Command-line entry point: `python run.py --help`."""
import os
import sys

from app.cli import main

if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # Skip interpreter teardown: OMPL's nanobind bindings print a harmless "leaked
    # instances" report there, which would follow every command's output.
    os._exit(code)
