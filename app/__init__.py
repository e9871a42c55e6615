"""BHG-6 dual-arm simulator: the engine behind `run.py`."""
import os


def _import_pybullet_quietly() -> None:
    # pybullet's C module prints a build-time banner on stderr when imported; it would
    # stand beside every one-line error message of the CLI.
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        import pybullet  # noqa: F401
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


_import_pybullet_quietly()
