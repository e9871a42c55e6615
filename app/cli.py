"""`python run.py ...`: list tasks, run one trial or a batch, run benchmarks.

Exit codes: 0 the trial succeeded, or the batch ran and no trial ended in `error`
(failures are results), or the benchmark / experiment ran; 1 a single trial did not
succeed, or a batch trial ended in `error`; 2 bad input (always one line on stderr,
never a traceback); 130 interrupted (Ctrl-C); 143 terminated (SIGTERM, e.g. a cluster
scheduler's time limit). Either stops a batch: its workers are killed and the records it
finished are kept.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from app.bench.command import bench_main
from app.engine import EngineBuildError, engine_main
from app.gripper.calibration import (PARAMS_ENV, CalibrationError, fit_joint_maps, joint_overrides,
                                     load_params_file, read_rows)
from app.cli_args import MAX_SEED, Parser, UsageError, positive_float, positive_int, seed, writable_folder
from app.task_api.conditions import ConditionError, parse_overrides
from app.sim.video import VIEWS
from app.trials.batch import BACKENDS, BatchSetupError, BatchSpec, run_batch
from app.trials.registry import TaskLoadError, TaskRef, builtin_tasks
from app.trials.runner import run_trial


class Terminated(Exception):
    """SIGTERM arrived: unwinds like Ctrl-C, so that a batch's `finally` kills its workers
    (by default the signal ends the process there and then, and they run on)."""


def _terminated(signum, frame):
    raise Terminated()


def main(argv: list[str]) -> int:
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminated) if in_main_thread else None
    try:
        return _main(argv)
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str]) -> int:
    try:
        argv = _take_params(argv)
        if argv[:1] == ["calibrate"]:
            return _calibrate(argv[1:])
        if argv[:1] == ["bench"]:
            return bench_main(argv[1:])
        if argv[:1] == ["experiment"]:
            return _experiment(argv[1:])
        if argv[:1] == ["new-task"]:
            return _new_task(argv[1:])
        if argv[:1] == ["report"]:
            return _report(argv[1:])
        if argv[:1] == ["engine"]:
            return engine_main(argv[1:])
        return _tasks(argv)
    except (UsageError, TaskLoadError, ConditionError, BatchSetupError, CalibrationError, EngineBuildError) as e:
        print(f"run.py: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("run.py: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("run.py: terminated", file=sys.stderr)
        return 143


def _task_parser() -> argparse.ArgumentParser:
    p = Parser(prog="run.py", description="BHG-6 dual-arm simulator. Without --trials, runs one trial of TASK. "
                "Other commands (each has --help): 'run.py bench {sim,gripper,planning,trial,batch,cloth_contact,fold_ceiling}', "
                "'run.py experiment NAME', 'run.py report' (the simulator against the paper), "
                "'run.py new-task NAME' (a task file to start from), 'run.py calibrate joint_fit --csv F --out P' "
                "(fit lab data; then --params P with any command), 'run.py engine {status,build,restore}' (PyBullet "
                "built so that cloth layers rest on each other).")
    p.add_argument("task", nargs="?", help="built-in task name (see --list)")
    p.add_argument("--list", action="store_true", help="list the built-in tasks")
    p.add_argument("--task-file", metavar="FILE", help="run the task defined in a Python file of yours")
    p.add_argument("--conditions", action="store_true", help="show the task's conditions and exit (--json: a list)")
    p.add_argument("--seed", type=seed, default=0, help=f"trial seed, 0 to {MAX_SEED} (first seed of a batch)")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                   help="fix a task condition (repeatable)")
    p.add_argument("--gui", action="store_true", help="watch the trial in the PyBullet window")
    p.add_argument("--verbose", action="store_true", help="let PyBullet's own start-up output through (--gui)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--debug-dir", metavar="DIR", help="write perception debug images of a single trial into DIR")
    p.add_argument("--video", metavar="FILE.mp4", help="record a single trial as an H.264 MP4")
    p.add_argument("--video-view", choices=VIEWS, default="both",
                   help="overview (table and arms), grippers (each gripper close up) or both (default)")
    p.add_argument("--trials", type=positive_int, help="run a batch of N trials (seeds S..S+N-1)")
    p.add_argument("--workers", type=positive_int,
                   help="concurrent batch trials (default: the CPU count, or the Ray cluster's CPUs)")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="where batch trials run: local processes (default) or a Ray cluster")
    p.add_argument("--address", metavar="HOST:PORT",
                   help="--backend ray: the cluster's head (default: RAY_ADDRESS, else a local Ray instance)")
    p.add_argument("--out", metavar="DIR", help="batch output folder (default: results/TASK-TIMESTAMP)")
    p.add_argument("--resume", action="store_true", help="continue the batch in --out, skipping done seeds")
    p.add_argument("--signals", action="store_true",
                   help="keep the signals the task records (ctx.record) in each trial record")
    p.add_argument("--wall-limit", type=positive_float, default=None, metavar="S",
                   help="kill a batch trial after S wall-clock seconds (default 600; a single trial ends at its "
                        "simulated time limit)")
    return p


def _tasks(argv: list[str]) -> int:
    args = _task_parser().parse_args(argv)
    if args.list:
        return _list(args.json)
    if args.task and args.task_file:
        raise UsageError(f"give a task name or --task-file FILE, not both ('{args.task}' and {args.task_file})")
    if not args.task and not args.task_file:
        raise UsageError("give a task name or --task-file FILE (see --list)")
    ref = TaskRef(file=args.task_file) if args.task_file else TaskRef(name=args.task)
    task_class = ref.load()
    if args.conditions:
        if args.json:
            print(json.dumps([c.as_dict() for c in task_class.conditions]))
        else:
            for c in task_class.conditions:
                print(c.describe())
        return 0
    if args.trials is not None and args.seed + args.trials - 1 > MAX_SEED:
        raise UsageError(f"--seed {args.seed} with --trials {args.trials} runs past the largest seed {MAX_SEED}")
    overrides = parse_overrides(task_class.conditions, args.assignments)
    if args.trials is None:
        for flag in ("workers", "out", "address", "wall_limit"):
            if getattr(args, flag) is not None:
                raise UsageError(f"--{flag.replace('_', '-')} needs --trials")
        if args.backend != "local":
            raise UsageError("--backend needs --trials")
        if args.resume:
            raise UsageError("--resume needs --trials")
        if args.gui and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                                   or os.environ.get("WAYLAND_DISPLAY")):
            # PyBullet's GUI would print a page of start-up output and exit the process.
            raise UsageError("--gui needs a display (DISPLAY is not set): run headless, or under xvfb-run")
        if args.debug_dir:
            writable_folder(args.debug_dir, "--debug-dir")
        if args.video:
            if not args.video.lower().endswith(".mp4"):
                raise UsageError("--video: the file name must end in .mp4")
            writable_folder(str(Path(args.video).resolve().parent), "--video")
        record = run_trial(ref, args.seed, overrides, gui=args.gui, debug_dir=args.debug_dir, video=args.video,
                           signals=args.signals, verbose=args.verbose, progress=True, video_view=args.video_view)
        print(record.to_json() if args.json else _trial_text(record))
        if args.debug_dir and not any(Path(args.debug_dir).iterdir()):
            print(f"run.py: note: {task_class.name} wrote no debug images into {args.debug_dir} (only tasks "
                  f"that use the camera's towel detection do)", file=sys.stderr)
        return 0 if record.success else 1
    if args.gui or args.debug_dir or args.video:
        raise UsageError("--gui, --debug-dir and --video are for one trial; not with --trials")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the batch to continue)")
    out = Path(args.out) if args.out else Path("results") / f"{task_class.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if args.address and args.backend != "ray":
        raise UsageError("--address is for --backend ray")
    spec = BatchSpec(ref, task_class.name, list(range(args.seed, args.seed + args.trials)), out, overrides,
                     workers=args.workers, resume=args.resume, wall_limit_s=args.wall_limit or 600.0,
                     signals=args.signals, backend=args.backend, address=args.address)
    summary = run_batch(spec, progress=not args.json)
    print(json.dumps(summary, indent=2) if args.json else _summary_text(summary, out))
    return 1 if summary["statuses"].get("error", 0) else 0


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
            f"records: {out / 'trials.jsonl'}, summary: {out / 'summary.json'}"
            + (f"\n{s['statuses']['error']} trial(s) ended in error (see their 'error' in the records): exit code 1"
               if s["statuses"].get("error") else ""))


def _experiment(argv: list[str]) -> int:
    from app import experiments

    def parser(add_help: bool, module=None) -> argparse.ArgumentParser:
        description = module.DESCRIPTION if module is not None else "The paper's experiments; ours beside the paper's."
        p = Parser(prog="run.py experiment", description=description, add_help=add_help)
        p.add_argument("name", help=f"one of: {', '.join(experiments.NAMES)}")
        p.add_argument("--json", action="store_true", help="print the result as JSON")
        p.add_argument("--plot", metavar="FILE.png", help="draw the result into a PNG file")
        if module is not None and hasattr(module, "add_arguments"):
            module.add_arguments(p)
        return p

    # The name first (without --help, which would answer before the experiment's own options exist).
    try:
        known, _ = parser(add_help=False).parse_known_args(argv)
    except UsageError:
        parser(add_help=True).parse_args(argv)   # prints the general help (-h), or says what is missing
        raise
    if known.name not in experiments.NAMES:
        raise UsageError(f"unknown experiment '{known.name}' (available: {', '.join(experiments.NAMES)})")
    module = experiments.load(known.name)
    args = parser(add_help=True, module=module).parse_args(argv)
    if args.plot:
        folder = Path(args.plot).resolve().parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            raise UsageError(f"--plot: cannot write into {folder}")
    result = module.run(args)
    print(json.dumps(result, indent=2) if args.json else module.report(result))
    if args.plot:
        module.plot(result, args.plot)
    return 0


def _take_params(argv: list[str]) -> list[str]:
    """`--params FILE` (anywhere, with any command): every gripper of this run and of its
    worker processes uses the calibrated parameters in FILE."""
    if "--params" not in argv and not any(a.startswith("--params=") for a in argv):
        return argv
    rest, path = [], None
    items = iter(argv)
    for item in items:
        if item == "--params":
            path = next(items, None)
            if path is None:
                raise UsageError("--params needs a file (from run.py calibrate)")
        elif item.startswith("--params="):
            path = item.split("=", 1)[1]
        else:
            rest.append(item)
    os.environ[PARAMS_ENV] = load_params_file(path)
    return rest


def _calibrate(argv: list[str]) -> int:
    p = Parser(prog="run.py calibrate", description="Fit the model to a real gripper's measurements and write a "
               "parameter file for --params. CSV: a header and rows joint,pressure_kpa,angle_deg (joint: tip, "
               "root_flexion or root_lateral; root_lateral's pressure is p_pos - p_neg).")
    p.add_argument("what", choices=["joint_fit"], help="joint_fit: each joint's pressure-angle line (k, b)")
    p.add_argument("--csv", required=True, metavar="FILE", help="the measurements")
    p.add_argument("--out", required=True, metavar="PARAMS.json", help="the parameter file to write")
    p.add_argument("--json", action="store_true", help="print joints.{name}.{k,b,rmse_deg} as JSON")
    args = p.parse_args(argv)
    fits = fit_joint_maps(read_rows(args.csv))
    overrides = joint_overrides(fits)
    out = Path(args.out)
    writable_folder(str(out.resolve().parent), "--out")
    out.write_text(json.dumps({"source": "joint_fit", "csv": str(Path(args.csv).resolve()), "joints": fits,
                               "gripper": {"joints": overrides}}, indent=2) + "\n")
    summary = {"joints": {j: {"k": f["k_deg_per_kpa"], "b": f["b_deg"], "rmse_deg": f["rmse_deg"]}
                          for j, f in fits.items()}, "out": str(out)}
    if args.json:
        print(json.dumps(summary))
    else:
        for j, f in fits.items():
            print(f"{j:<13} k {f['k_deg_per_kpa']:.4f} deg/kPa  b {f['b_deg']:+.2f} deg  RMSE {f['rmse_deg']:.3f} deg "
                  f"({f['rows']} rows)")
        print(f"wrote {out}: use it with  python run.py --params {out} TASK  (or experiment / report)")
    return 0


def _report(argv: list[str]) -> int:
    from app import experiments
    from app.report.build import build_report

    p = Parser(prog="run.py report", description="Run every experiment and a small batch of every task; write "
               "DIR/report.md, a self-contained DIR/report.html and DIR/report.json: every number the paper gives "
               "beside ours, labelled reproduced, not reproduced, calibrated or model check.")
    p.add_argument("--out", metavar="DIR", help="output folder (default: results/report-TIMESTAMP)")
    p.add_argument("--quick", action="store_true", help="a smaller run: 2 seeds a task, a small Fig. 13 grid "
                   "(about 10 minutes on 2 cores; the full report takes over an hour)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="where task trials run")
    p.add_argument("--workers", type=positive_int, help="concurrent trials (default: every CPU)")
    p.add_argument("--tasks", help="comma-separated tasks (default: every built-in task)")
    p.add_argument("--experiments", help=f"comma-separated (default: all of {', '.join(experiments.NAMES)})")
    p.add_argument("--seeds", type=positive_int, help="seeds a task (default 2 quick, 10 full)")
    args = p.parse_args(argv)

    def chosen(text, known, what):
        if text is None:
            return None
        names = [n.strip() for n in text.split(",") if n.strip()]
        unknown = [n for n in names if n not in known]
        if unknown:
            raise UsageError(f"--{what}: unknown {', '.join(unknown)} (available: {', '.join(sorted(known))})")
        return names

    tasks = chosen(args.tasks, builtin_tasks(), "tasks")
    names = chosen(args.experiments, experiments.NAMES, "experiments")
    out = Path(args.out) if args.out else Path("results") / f"report-{time.strftime('%Y%m%d-%H%M%S')}"
    writable_folder(str(out), "--out")
    report = build_report(out, args.quick, args.backend, args.workers, tasks, names, args.seeds)
    counts = {}
    for row in report["paper_rows"]:
        counts[row["label"]] = counts.get(row["label"], 0) + 1
    print(f"report: {out / 'report.html'} (also report.md, report.json), {report['run_time_s'] / 60:.1f} min; "
          f"paper rows: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    return 0


def _new_task(argv: list[str]) -> int:
    from app.task_api.template import NAME_PATTERN, write_template

    p = Parser(prog="run.py new-task", description="Write a commented task file that runs as is (it picks a box).")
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
    writable_folder(str(path.resolve().parent), "--out")
    write_template(args.name, path)
    print(f"wrote {path}: run it with  python run.py --task-file {path} --seed 1")
    return 0
