"""`run.py bench WHAT ...`: each benchmark with its own options and help."""
from __future__ import annotations

import json
import os

from app.cli_args import Parser, UsageError, positive_int, seed


def _parser() -> Parser:
    p = Parser(prog="run.py bench", description="Benchmarks that print numbers (each has --help).")
    sub = p.add_subparsers(dest="what", required=True, parser_class=Parser, metavar="{sim,gripper,planning,trial,batch,cloth_contact,fold_ceiling}")

    def bench(name: str, text: str) -> Parser:
        b = sub.add_parser(name, help=text, description=text)
        b.add_argument("--json", action="store_true", help="print the result as JSON")
        return b

    b = bench("sim", "per physics step: bare stepSimulation, with the grippers' pneumatics, and the app's control "
                     "loop, in the same scene")
    b.add_argument("--repeats", type=positive_int, default=3, help="measurement rounds (median reported)")
    b.add_argument("--scene", choices=["arms", "full", "both", "towel"], default="both",
                   help="arms (no grippers), full (both BHG-6), both (default), or towel (physics step by what the "
                        "towel does: absent, on the table awake / asleep, in the air)")
    b = bench("gripper", "per-step cost of both grippers' pneumatics and torque law vs a bare physics step")
    b.add_argument("--repeats", type=positive_int, default=3, help="measurement rounds (median reported)")
    b = bench("planning", "OMPL planners on seeded single-arm, cluttered and dual-arm queries, with the exact and "
                          "the fast collision checker")
    b.add_argument("--queries", type=positive_int, default=54, help="number of queries (>= 3)")
    b.add_argument("--planners", default="RRTConnect,PRMstar,RRTstar,BITstar", help="comma-separated")
    b.add_argument("--checker", choices=["exact", "fast", "both"], default="both",
                   help="the search's collision checker (the final re-check is always exact)")
    b = bench("trial", "one trial's wall time split into physics, robot models, planning, perception and the rest")
    b.add_argument("task", help="the built-in task to run")
    b.add_argument("--seed", type=seed, default=1, help="the seed (default 1)")
    b.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                   help="fix a task condition (repeatable)")
    b.add_argument("--variants", default="rest,awake",
                   help="comma-separated, run in turn on the same seed: rest (default scene), awake (the towel "
                        "never sleeps)")
    b = bench("batch", "trials per minute and overhead per trial of each trial-pool backend, on the same seeds")
    b.add_argument("task", nargs="?", default="reach", help="the built-in task (default reach)")
    b.add_argument("--backend", choices=["local", "ray", "both"], default="both", help="which backends")
    b.add_argument("--trials", type=positive_int, default=8, help="trials per backend")
    b.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, help="concurrent trials")
    b = bench("cloth_contact", "does PyBullet hold one cloth layer on another? two stacked sheets, the upper one "
                               "shifted sideways by 0-14 mm, overhanging the lower one's edge or wholly over it; "
                               "their separation after 2 s; a sheet dragged across another; how far one cell of a "
                               "sheet past the table's edge droops (bending)")
    b = bench("fold_ceiling", "the fold task's towel folded twice by a perfect hand (the whole half turned over, a bar "
                              "along the edge, or one point), judged by the task's own rule: a model check of the "
                              "towel and the judge, not a robot")
    b.add_argument("--nodes", default="10,16", help="comma-separated towel grids, nodes per side (default 10,16)")
    return p


def _node_counts(text: str) -> tuple[int, ...]:
    try:
        counts = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        counts = ()
    if not counts or any(not 6 <= n <= 26 for n in counts):
        raise UsageError(f"--nodes: give whole numbers 6-26, comma-separated (not '{text}')")
    return counts


def bench_main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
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
        from app.task_api.conditions import parse_overrides
        from app.trials.registry import TaskRef
        ref = TaskRef(name=args.task)
        overrides = parse_overrides(ref.load().conditions, args.assignments)
        variants = [v.strip() for v in args.variants.split(",") if v.strip()]
        unknown = [v for v in variants if v not in VARIANTS]
        if unknown or not variants:
            raise UsageError(f"--variants: unknown {', '.join(unknown) or '(none)'} (available: {', '.join(VARIANTS)})")
        result = run_trial_bench(ref, args.seed, overrides, tuple(variants))
    elif args.what == "batch":
        from app.bench.batch_bench import format_report, run_batch_bench
        from app.trials.batch import BatchSetupError
        from app.trials.registry import builtin_tasks
        if args.task not in builtin_tasks():
            raise UsageError(f"bench batch: unknown task '{args.task}' (see run.py --list)")
        backends = ("local", "ray") if args.backend == "both" else (args.backend,)
        try:
            result = run_batch_bench(args.task, args.trials, backends, args.workers)
        except BatchSetupError as e:
            raise UsageError(str(e)) from None
    elif args.what == "cloth_contact":
        from app.bench.cloth_contact_bench import format_report, run_cloth_contact_bench
        result = run_cloth_contact_bench()
    elif args.what == "fold_ceiling":
        from app.bench.fold_ceiling_bench import format_report, run_fold_ceiling_bench
        result = run_fold_ceiling_bench(_node_counts(args.nodes))
    elif args.what == "gripper":
        from app.bench.gripper_bench import format_report, run_gripper_bench
        result = run_gripper_bench(repeats=args.repeats)
    elif args.scene == "towel":
        from app.bench.sim_bench import format_towel_report as format_report, run_towel_bench
        result = run_towel_bench(repeats=args.repeats)
    else:
        from app.bench.sim_bench import format_report, run_sim_bench
        scenes = ("arms", "full") if args.scene == "both" else (args.scene,)
        result = run_sim_bench(repeats=args.repeats, scenes=scenes)
    print(json.dumps(result, indent=2) if args.json else format_report(result))
    return 0
