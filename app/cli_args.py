"""What every `run.py` command shares: the one-line usage error, a parser that raises
it instead of printing usage and exiting, and the checked argument types."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

MAX_SEED = 2**63 - 1  # OMPL seeds its generator with seed + 1 as a 64-bit integer


class UsageError(Exception):
    """Bad input; the message is one line for the user (exit code 2)."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print usage and exit; we want one line
        raise UsageError(message)


def _typed(kind, test, wanted):
    def convert(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}") from None
        if not test(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}")
        return value
    return convert


seed = _typed(int, lambda v: 0 <= v <= MAX_SEED, f"a whole number from 0 to {MAX_SEED}")
positive_int = _typed(int, lambda v: v >= 1, "a whole number >= 1")
positive_float = _typed(float, lambda v: v > 0 and v == v, "a number > 0")


def writable_folder(path: str, flag: str) -> None:
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{flag}: cannot create {path}: {e.strerror}") from None
    if not os.access(folder, os.W_OK):
        raise UsageError(f"{flag}: cannot write into {path}")
