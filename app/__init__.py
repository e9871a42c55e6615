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


def _same_blas_kernels_on_every_x86_machine() -> None:
    # numpy's OpenBLAS picks its kernels by CPU, and they round differently: turn_pen
    # seed 0 rolled the pen 2.4 deg with the Haswell/Zen kernels and 16.5 deg with the
    # Nehalem ones (the IK and the controllers' small matrix products feed the physics).
    # Same seed, same outcome on every worker needs one kernel everywhere: Haswell's
    # (AVX2 + FMA, what most x86 servers since 2013 have). Only before numpy loads, only
    # where the CPU can run it, and never over a choice the user made.
    import sys
    if "numpy" not in sys.modules and "OPENBLAS_CORETYPE" not in os.environ and cpu_runs_haswell_kernels():
        os.environ["OPENBLAS_CORETYPE"] = "Haswell"


def cpu_runs_haswell_kernels() -> bool:
    """An x86 CPU with AVX2 and FMA (read from /proc/cpuinfo; False where there is none)."""
    import platform
    if platform.machine() not in ("x86_64", "AMD64"):
        return False
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split() for line in f if line.startswith("flags")), [])
    except OSError:
        return False
    return "avx2" in flags and "fma" in flags


_same_blas_kernels_on_every_x86_machine()
_import_pybullet_quietly()
