"""`python run.py ...`: list tasks, run one trial or a batch, run benchmarks.

Exit codes: 0 the trial succeeded (or the batch / benchmark ran), 1 a single trial
did not succeed, 2 bad input (always one line on stderr, never a traceback).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from app.task_api.conditions import ConditionError, parse_overrides
from app.trials.batch import BACKENDS, BatchSetupError, BatchSpec, run_batch
from app.trials.registry import TaskLoadError, TaskRef, builtin_tasks
from app.trials.runner import run_trial


class UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print usage and exit; we want one line
        raise UsageError(message)


def main(argv: list[str]) -> int:
    try:
        if argv[:1] == ["bench"]:
            return _bench(argv[1:])
        if argv[:1] == ["experiment"]:
            return _experiment(argv[1:])
        if argv[:1] == ["new-task"]:
            return _new_task(argv[1:])
        return _tasks(argv)
    except (UsageError, TaskLoadError, ConditionError, BatchSetupError) as e:
        print(f"run.py: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("run.py: interrupted", file=sys.stderr)
        return 130


def _task_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="run.py", description="BHG-6 dual-arm simulator. Sub-commands: 'run.py bench "
                "{sim,gripper,planning,trial}', 'run.py experiment NAME', 'run.py new-task NAME' (a task file to start "
                "from). Without --trials, runs one trial of TASK.")
    p.add_argument("task", nargs="?", help="built-in task name (see --list)")
    p.add_argument("--list", action="store_true", help="list the built-in tasks")
    p.add_argument("--task-file", metavar="FILE", help="run the task defined in a Python file of yours")
    p.add_argument("--conditions", action="store_true", help="show the task's conditions and exit")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="trial seed (first seed of a batch)")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                   help="fix a task condition (repeatable)")
    p.add_argument("--gui", action="store_true", help="watch the trial in the PyBullet window")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--debug-dir", metavar="DIR", help="write perception debug images of a single trial into DIR")
    p.add_argument("--video", metavar="FILE.mp4", help="record a single trial from a camera beside the table")
    p.add_argument("--trials", type=_positive_int, help="run a batch of N trials (seeds S..S+N-1)")
    p.add_argument("--workers", type=_positive_int,
                   help="concurrent batch trials (default: the CPU count, or the Ray cluster's CPUs)")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="where batch trials run: local processes (default) or a Ray cluster")
    p.add_argument("--address", metavar="HOST:PORT",
                   help="--backend ray: the cluster's head (default: RAY_ADDRESS, else a local Ray instance)")
    p.add_argument("--out", metavar="DIR", help="batch output folder (default: results/TASK-TIMESTAMP)")
    p.add_argument("--resume", action="store_true", help="continue the batch in --out, skipping done seeds")
    p.add_argument("--signals", action="store_true",
                   help="keep the signals the task records (ctx.record) in each trial record")
    p.add_argument("--wall-limit", type=_positive_float, default=600.0, metavar="S",
                   help="kill a batch trial after S wall-clock seconds (default 600)")
    return p


def _tasks(argv: list[str]) -> int:
    args = _task_parser().parse_args(argv)
    if args.list:
        return _list(args.json)
    if bool(args.task) == bool(args.task_file):
        raise UsageError("give a task name or --task-file FILE (see --list)")
    ref = TaskRef(file=args.task_file) if args.task_file else TaskRef(name=args.task)
    task_class = ref.load()
    if args.conditions:
        for c in task_class.conditions:
            print(c.describe())
        return 0
    overrides = parse_overrides(task_class.conditions, args.assignments)
    if args.trials is None:
        for flag in ("workers", "out", "address"):
            if getattr(args, flag) is not None:
                raise UsageError(f"--{flag} needs --trials")
        if args.backend != "local":
            raise UsageError("--backend needs --trials")
        if args.resume:
            raise UsageError("--resume needs --trials")
        if args.gui and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                                   or os.environ.get("WAYLAND_DISPLAY")):
            # PyBullet's GUI would print a page of start-up output and exit the process.
            raise UsageError("--gui needs a display (DISPLAY is not set): run headless, or under xvfb-run")
        if args.debug_dir:
            _writable_folder(args.debug_dir, "--debug-dir")
        if args.video:
            if not args.video.lower().endswith(".mp4"):
                raise UsageError("--video: the file name must end in .mp4")
            _writable_folder(str(Path(args.video).resolve().parent), "--video")
        record = run_trial(ref, args.seed, overrides, gui=args.gui, debug_dir=args.debug_dir, video=args.video,
                           signals=args.signals)
        print(record.to_json() if args.json else _trial_text(record))
        return 0 if record.success else 1
    if args.gui or args.debug_dir or args.video:
        raise UsageError("--gui, --debug-dir and --video are for one trial; not with --trials")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the batch to continue)")
    out = Path(args.out) if args.out else Path("results") / f"{task_class.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if args.address and args.backend != "ray":
        raise UsageError("--address is for --backend ray")
    spec = BatchSpec(ref, task_class.name, list(range(args.seed, args.seed + args.trials)), out, overrides,
                     workers=args.workers, resume=args.resume, wall_limit_s=args.wall_limit,
                     signals=args.signals, backend=args.backend, address=args.address)
    summary = run_batch(spec, progress=not args.json)
    print(json.dumps(summary, indent=2) if args.json else _summary_text(summary, out))
    return 0


def _list(as_json: bool) -> int:
    found = builtin_tasks()
    if as_json:
        print(json.dumps([{"name": n, "description": c.description} for n, c in sorted(found.items())]))
    else:
        width = max(map(len, found), default=0)
        for name, cls in sorted(found.items()):
            print(f"{name:<{width}}  {cls.description}")
    return 0


def _trial_text(r) -> str:
    lines = [f"{r.task}  seed {r.seed}: {r.status.upper()}  (success={r.success})"]
    lines += [f"  {k} = {v:.4g}" if isinstance(v, float) else f"  {k} = {v}" for k, v in r.metrics.items()]
    if r.detail:
        lines.append(f"  detail: {r.detail}")
    if r.error:
        lines.append(f"  error: {r.error}")
    if r.signals:
        lines.append("  signals: " + ", ".join(f"{k} ({len(v['t'])} samples)" for k, v in r.signals.items()))
    lines.append(f"  sim time {r.sim_time_s:.2f} s, wall time {r.wall_time_s:.2f} s")
    return "\n".join(lines)


def _summary_text(s: dict, out: Path) -> str:
    statuses = ", ".join(f"{k} {v}" for k, v in s["statuses"].items())
    return (f"{s['task']}: {s['trials']} trials, {s['successes']} successes, success rate "
            f"{100 * s['success_rate']:.1f}% (95% CI {100 * s['ci95_low']:.1f}-{100 * s['ci95_high']:.1f}%)\n"
            f"statuses: {statuses}\n"
            f"median wall time per trial: {s['median_wall_time_s']:.2f} s\n"
            f"records: {out / 'trials.jsonl'}, summary: {out / 'summary.json'}")


def _bench(argv: list[str]) -> int:
    p = _Parser(prog="run.py bench", description="Benchmarks that print numbers.")
    p.add_argument("what", choices=["sim", "gripper", "planning", "trial", "batch"],
                   help="sim: control loop vs bare physics; gripper: pneumatics + torque law per step; "
                        "planning: OMPL planners on seeded dual-arm queries; trial: one trial's wall time "
                        "split into physics, robot models, planning, perception and the rest; batch: trials "
                        "per minute and overhead per trial of each trial-pool backend")
    p.add_argument("task", nargs="?", help="trial: the built-in task to run; batch: the task (default reach)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--repeats", type=_positive_int, default=3, help="measurement rounds (median reported)")
    p.add_argument("--scene", choices=["arms", "full", "both", "towel"], default="both",
                   help="sim: arms (no grippers), full (both BHG-6), both (default), or towel (physics "
                        "step by what the towel does: absent, on the table awake / asleep, in the air)")
    p.add_argument("--queries", type=_positive_int, default=54, help="planning: number of queries (>= 3)")
    p.add_argument("--planners", default="RRTConnect,PRMstar,RRTstar,BITstar", help="planning: comma-separated")
    p.add_argument("--checker", choices=["exact", "fast", "both"], default="both",
                   help="planning: the search's collision checker (the final re-check is always exact)")
    p.add_argument("--seed", type=_non_negative_int, default=1, help="trial: the seed (default 1)")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                   help="trial: fix a task condition (repeatable)")
    p.add_argument("--variants", default="rest,awake",
                   help="trial: comma-separated, run in turn on the same seed: rest (default scene), "
                        "awake (the towel never sleeps)")
    p.add_argument("--backend", choices=["local", "ray", "both"], default="both", help="batch: which backends")
    p.add_argument("--trials", type=_positive_int, default=8, help="batch: trials per backend")
    p.add_argument("--workers", type=_positive_int, default=os.cpu_count() or 1, help="batch: concurrent trials")
    args = p.parse_args(argv)
    if args.task is not None and args.what not in ("trial", "batch"):
        raise UsageError(f"bench {args.what} takes no task name")
    if args.what == "planning":
        from app.bench.planning_bench import format_report, run_planning_bench
        from planners.ompl_planner import PLANNERS
        chosen = [n.strip() for n in args.planners.split(",") if n.strip()]
        unknown = [n for n in chosen if n not in PLANNERS]
        if unknown or not chosen:
            raise UsageError(f"--planners: unknown {', '.join(unknown) or '(none)'} (available: {', '.join(PLANNERS)})")
        if args.queries < 3:
            raise UsageError("--queries must be at least 3 (one per query family)")
        checkers = ("exact", "fast") if args.checker == "both" else (args.checker,)
        result = run_planning_bench(args.queries, tuple(chosen), checkers=checkers)
    elif args.what == "trial":
        from app.bench.trial_bench import VARIANTS, format_report, run_trial_bench
        if not args.task:
            raise UsageError("bench trial needs a task name (see run.py --list)")
        ref = TaskRef(name=args.task)
        overrides = parse_overrides(ref.load().conditions, args.assignments)
        variants = [v.strip() for v in args.variants.split(",") if v.strip()]
        unknown = [v for v in variants if v not in VARIANTS]
        if unknown or not variants:
            raise UsageError(f"--variants: unknown {', '.join(unknown) or '(none)'} (available: {', '.join(VARIANTS)})")
        result = run_trial_bench(ref, args.seed, overrides, tuple(variants))
    elif args.what == "batch":
        from app.bench.batch_bench import format_report, run_batch_bench
        task = args.task or "reach"
        if task not in builtin_tasks():
            raise UsageError(f"bench batch: unknown task '{task}' (see run.py --list)")
        backends = ("local", "ray") if args.backend == "both" else (args.backend,)
        try:
            result = run_batch_bench(task, args.trials, backends, args.workers)
        except BatchSetupError as e:
            raise UsageError(str(e)) from None
    elif args.what == "gripper":
        from app.bench.gripper_bench import format_report, run_gripper_bench
        result = run_gripper_bench(repeats=args.repeats)
    else:
        if args.scene == "towel":
            from app.bench.sim_bench import format_towel_report as format_report, run_towel_bench
            result = run_towel_bench(repeats=args.repeats)
        else:
            from app.bench.sim_bench import format_report, run_sim_bench
            scenes = ("arms", "full") if args.scene == "both" else (args.scene,)
            result = run_sim_bench(repeats=args.repeats, scenes=scenes)
    print(json.dumps(result, indent=2) if args.json else format_report(result))
    return 0


def _experiment(argv: list[str]) -> int:
    from app import experiments

    p = _Parser(prog="run.py experiment", description="The paper's experiments; ours beside the paper's numbers.")
    p.add_argument("name", help=f"one of: {', '.join(experiments.NAMES)}")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="draw the result into a PNG file")
    known, _ = p.parse_known_args(argv)
    if known.name not in experiments.NAMES:
        raise UsageError(f"unknown experiment '{known.name}' (available: {', '.join(experiments.NAMES)})")
    module = experiments.load(known.name)
    if hasattr(module, "add_arguments"):
        module.add_arguments(p)
    args = p.parse_args(argv)
    if args.plot:
        folder = Path(args.plot).resolve().parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            raise UsageError(f"--plot: cannot write into {folder}")
    result = module.run(args)
    print(json.dumps(result, indent=2) if args.json else module.report(result))
    if args.plot:
        module.plot(result, args.plot)
    return 0


def _new_task(argv: list[str]) -> int:
    from app.task_api.template import NAME_PATTERN, write_template

    p = _Parser(prog="run.py new-task", description="Write a commented task file that runs as is (it picks a box).")
    p.add_argument("name", help="the task's name: lower-case letters, digits and underscores")
    p.add_argument("--out", metavar="FILE.py", help="where to write it (default: NAME.py here)")
    args = p.parse_args(argv)
    if not NAME_PATTERN.match(args.name):
        raise UsageError(f"task name {args.name!r}: use lower-case letters, digits and underscores, "
                         f"starting with a letter")
    if args.name in builtin_tasks():
        raise UsageError(f"'{args.name}' is a built-in task: choose another name")
    path = Path(args.out or f"{args.name}.py")
    if path.suffix != ".py":
        raise UsageError("--out: the file name must end in .py")
    if path.exists():
        raise UsageError(f"{path} already exists: choose another name or --out")
    _writable_folder(str(path.resolve().parent), "--out")
    write_template(args.name, path)
    print(f"wrote {path}: run it with  python run.py --task-file {path} --seed 1")
    return 0


def _writable_folder(path: str, flag: str) -> None:
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{flag}: cannot create {path}: {e.strerror}") from None
    if not os.access(folder, os.W_OK):
        raise UsageError(f"{flag}: cannot write into {path}")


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


_non_negative_int = _typed(int, lambda v: v >= 0, "a whole number >= 0")
_positive_int = _typed(int, lambda v: v >= 1, "a whole number >= 1")
_positive_float = _typed(float, lambda v: v > 0 and v == v, "a number > 0")
