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


def _same_numeric_kernels_on_every_x86_machine() -> None:
    # numpy picks its kernels by CPU, and they round differently, which the physics
    # amplifies (the IK and the controllers' small matrix products feed it): turn_pen
    # seed 0 rolled the pen 2.4 deg with OpenBLAS's Haswell/Zen kernels and 16.5 deg with
    # the Nehalem ones; on an AVX-512 CPU numpy's own exp and log (SVML) differ in the
    # last bit from the AVX2 ones, and fold_towel seed 1 scored 0.825 instead of 0.812.
    # Same seed, same outcome on every worker needs one path everywhere: AVX2 + FMA
    # (what most x86 servers since 2013 have). Only before numpy loads, only where the
    # CPU can run it, and never over a choice the user made.
    import sys
    if not cpu_runs_haswell_kernels():
        return
    if "numpy" in sys.modules:
        # Too late to choose: say so, or a script's trials differ from run.py's unseen
        # (fold_towel seed 1, fold 1: mirror 0.820 against 0.805).
        if "NPY_DISABLE_CPU_FEATURES" not in os.environ:
            import warnings
            warnings.warn("numpy was imported before app, so its kernels follow this CPU and trials may not "
                          "come out as run.py's do: import app (or any part of it) before numpy",
                          RuntimeWarning, stacklevel=3)
        return
    os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", _numpy_avx512_targets())


def _numpy_avx512_targets() -> str:
    """numpy's names for its AVX-512 dispatch targets (numpy 2.4 regrouped them; a name
    it does not dispatch only draws a warning, a target the CPU lacks is skipped)."""
    from importlib import metadata
    try:
        major, minor = (int(part) for part in metadata.version("numpy").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        major, minor = 0, 0
    if (major, minor) >= (2, 4):
        return "X86_V4 AVX512_ICL AVX512_SPR"
    return "AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"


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


_same_numeric_kernels_on_every_x86_machine()
_import_pybullet_quietly()
