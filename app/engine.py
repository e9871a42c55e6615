"""Which physics engine runs the simulation, and a build of PyBullet whose cloth
layers rest on each other, push each other by equal and opposite impulses and hold
each other by friction inside the contact solve (`run.py engine`).

PyBullet 3.2.7 (the PyPI wheel) resolves cloth-on-cloth contact with repulsion and
friction impulses between a node and a face (`btSoftBody::applyRepulsionForce`),
applied after its contact solve, and skips a side that touches a rigid body
("constrained"), giving the other side twice the impulse instead. Its deformable world
touches cloth to rigid bodies through faces only, and a face near one marks all three
of its nodes as touching it, so:
1. a folded towel's upper layer, which meets the table at the crease, gets no push
   from the layer under it there and sinks through it, row after row (docs/folding.md;
   `bench cloth_contact`);
2. where the lower layer touches the table, the upper layer's nodes take a doubled
   impulse and the lower layer none: momentum is made from nothing, and a folded
   towel left alone on the table slid on by itself, 11-27 cm in a few seconds;
3. the table's friction never meets the cloth's own impulses (they come after the
   solve), so a layer on the table is dragged by cloth sliding over it where Coulomb
   holds it, and a second fold dragged the stack it was laid on by 3-13 cm.
4. the contact is a node against a face only, so two edges of the cloth (a crease over
   a crease) pass through each other between their nodes.
The build (app/engine_edits.py) skips and doubles nothing (1, 2), solves cloth on
cloth with the rest of the contacts as an inelastic contact with Coulomb friction (3),
with a constraint class Bullet has but never uses, and adds edge-against-edge contact,
solved the same way (4); it also makes the cloth's implicit solve cheaper without changing
a bit of its result (app/engine_edits_speed.py) and keeps the repulsion's shuffle state per
body, so a trial repeats within a process (change 5). A towel without self-collision
(pick_towel, pass_towel) has no cloth-on-cloth contact and simulates identically; the
wheel stays the default install: the build takes 4 minutes on an idle 2-core machine.

The build carries a local version label (`3.2.7+bhg6.cloth7`), which trial batches
record (`batch.json`: `engine`) so that results from different engines never mix.
Earlier labels: `cloth6` (1-4: the same records as `cloth7` for a fresh process's trial, to
every digit, docs/folding.md session 35), `cloth5` (1-3), `cloth2` (1 and 2 only), `cloth1`
(part of 1; docs/folding.md).
"""
from __future__ import annotations

import subprocess
import sys
import tarfile
import tempfile
from importlib import metadata
from pathlib import Path

from app.cli_args import Parser, UsageError, writable_folder
from app.engine_edits import EDITS

BASE_VERSION = "3.2.7"
LABEL = "bhg6.cloth7"
PATCHED_VERSION = f"{BASE_VERSION}+{LABEL}"
SETUP_VERSION = f"version='{BASE_VERSION}',"


class EngineBuildError(Exception):
    """The engine could not be built or installed; one line for the user."""


def engine_version() -> str:
    """The installed PyBullet's version: '3.2.7' for the wheel, '3.2.7+bhg6.cloth7' for our build."""
    try:
        return metadata.version("pybullet")
    except metadata.PackageNotFoundError:
        return "unknown"


def cloth_layers_patched() -> bool:
    return engine_version().endswith("+" + LABEL)


def patch_source(root: Path) -> None:
    """Apply the changes to an unpacked PyBullet source tree (and label its version).
    Refuses, naming the file, if the source is not the one the change was written for."""
    edits = []
    files = {**EDITS, "setup.py": ((SETUP_VERSION, f"version='{PATCHED_VERSION}',"),)}
    for relative, changes in files.items():
        path = root / relative
        if not path.exists():
            raise EngineBuildError(f"{path} is missing: not a PyBullet {BASE_VERSION} source tree")
        text = path.read_text()
        for old, new in changes:
            if text.count(old) != 1:
                first_line = old.strip().splitlines()[0]
                raise EngineBuildError(f"{path}: expected exactly one '{first_line}' (PyBullet {BASE_VERSION}); "
                                       "the source differs, so nothing was changed")
            text = text.replace(old, new)
        edits.append((path, text))
    for path, text in edits:   # all checked first: never a half-patched tree
        path.write_text(text)


def _run(command: list[str], what: str, cwd: Path | None = None) -> None:
    print("+ " + " ".join(command), flush=True)
    if subprocess.run(command, cwd=cwd).returncode != 0:
        raise EngineBuildError(f"{what} failed (command above)")


def build(wheel_dir: Path, install: bool = True) -> Path:
    """Download PyBullet's source from PyPI, patch it, build a wheel into `wheel_dir`
    and (by default) install it into this Python environment in place of the wheel."""
    wheel_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bhg6-engine-") as tmp:
        tmp = Path(tmp)
        _run([sys.executable, "-m", "pip", "download", f"pybullet=={BASE_VERSION}", "--no-binary", ":all:",
              "--no-deps", "-d", str(tmp)], "downloading the PyBullet source")
        archives = list(tmp.glob("pybullet-*.tar.gz"))
        if len(archives) != 1:
            raise EngineBuildError(f"expected one pybullet source archive in {tmp}, found {len(archives)}")
        with tarfile.open(archives[0]) as archive:
            safe = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}  # Python >= 3.10.12
            archive.extractall(tmp, **safe)
        root = tmp / f"pybullet-{BASE_VERSION}"
        patch_source(root)
        print(f"patched {', '.join(EDITS)} and labelled the version {PATCHED_VERSION}; compiling (~4 min on 2 idle cores)",
              flush=True)
        _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(wheel_dir), str(root)],
             "building the wheel")
    wheels = sorted(wheel_dir.glob(f"pybullet-{PATCHED_VERSION}-*.whl"))
    if not wheels:
        raise EngineBuildError(f"no pybullet {PATCHED_VERSION} wheel in {wheel_dir} after the build")
    if install:
        install_wheel(wheels[-1])
    return wheels[-1]


def install_wheel(wheel: Path) -> None:
    _run([sys.executable, "-m", "pip", "install", "--force-reinstall", "--no-deps", str(wheel)],
         "installing the wheel")


def restore_wheel() -> None:
    """Back to PyPI's PyBullet."""
    _run([sys.executable, "-m", "pip", "install", "--force-reinstall", "--no-deps", f"pybullet=={BASE_VERSION}"],
         "installing PyPI's wheel")


def engine_main(argv: list[str]) -> int:
    """`run.py engine status|build|restore`."""
    p = Parser(prog="run.py engine", description="Which PyBullet runs the simulation; build and install the one "
               "whose cloth layers rest on each other and hold each other by friction (app/engine_edits.py; "
               "~4 min to compile on 2 cores), or go back to PyPI's wheel.")
    p.add_argument("action", choices=("status", "build", "restore"))
    p.add_argument("--wheel-dir", metavar="DIR", default="results/engine",
                   help="build: where the wheel is written (default results/engine)")
    p.add_argument("--no-install", action="store_true", help="build: write the wheel, do not install it")
    p.add_argument("--install", metavar="WHEEL", help="build: install this wheel from an earlier build instead")
    args = p.parse_args(argv)
    if args.action == "status":
        patched = cloth_layers_patched()
        print(f"pybullet {engine_version()}: "
              + ("cloth layers rest on each other (this project's build)" if patched else
                 "PyPI's wheel (a cloth layer touching a rigid body sinks into the layer under it)"))
        return 0
    if args.action == "restore":
        restore_wheel()
        return 0
    if args.install:
        wheel = Path(args.install)
        if not wheel.is_file():
            raise UsageError(f"--install: no such file: {wheel}")
        install_wheel(wheel)
        return 0
    writable_folder(args.wheel_dir, "--wheel-dir")
    wheel = build(Path(args.wheel_dir), install=not args.no_install)
    print(f"built {wheel}" + ("" if args.no_install else " and installed it; 'run.py engine restore' undoes it"))
    return 0
