"""`run.py report`: run every experiment and a small batch of every task, then write
the simulator-vs-paper report (report.md, a self-contained report.html, report.json).

`quick` shrinks what runs (2 seeds a task, a 2 x 3 cell approach-tolerance grid, one
seed of the tug-of-war) to finish in minutes on two cores; the full report runs the
experiments with their defaults (the approach-tolerance grid alone is 220 towel
trials) and 10 seeds a task. Task batches and the pool experiments run on the chosen
backend. Each batch's records stay in DIR/tasks/TASK/ (so the numbers can be traced).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace

from tqdm import tqdm

from app import experiments
from app.engine import engine_version
from app.report.paper_rows import paper_rows
from app.report.render import write_html, write_markdown
from app.trials.batch import BatchSpec, run_batch
from app.trials.registry import TaskRef, builtin_tasks

QUICK_ARGS = {"approach_tolerance": {"angles": (0.0, 45.0), "errors": (0.0, 1.0, 2.0), "seeds": 1,
                                     "compliance": "on"},
              "tug_stress": {"seeds": 1}}
FULL_ARGS = {"approach_tolerance": {"seeds": 2}, "tug_stress": {"seeds": 2}}


def _experiment_args(name: str, quick: bool, pool: dict) -> SimpleNamespace:
    args = dict((QUICK_ARGS if quick else FULL_ARGS).get(name, {}))
    return SimpleNamespace(**args, **pool)


def build_report(out: Path, quick: bool = False, backend: str = "local", workers: int | None = None,
                 tasks: list[str] | None = None, names: list[str] | None = None, seeds: int | None = None) -> dict:
    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(exist_ok=True)
    tasks = tasks if tasks is not None else sorted(builtin_tasks())
    names = names if names is not None else list(experiments.NAMES)
    seeds = seeds or (2 if quick else 10)
    pool = {"workers": workers, "backend": backend, "address": None}
    results, figures, task_summaries = {}, {}, {}
    with tqdm(total=len(names) + len(tasks), desc="report", unit="step", file=sys.stderr, disable=None) as bar:
        for name in names:
            bar.set_postfix_str(f"experiment {name}")
            module = experiments.load(name)
            results[name] = module.run(_experiment_args(name, quick, pool))
            figure = out / "figures" / f"{name}.png"
            module.plot(results[name], str(figure))
            figures[name] = figure
            bar.update(1)
        for task in tasks:
            bar.set_postfix_str(f"task {task}")
            spec = BatchSpec(TaskRef(name=task), task, list(range(seeds)), out / "tasks" / task, workers=workers,
                             backend=backend, resume=True)
            task_summaries[task] = run_batch(spec, progress=False)
            bar.update(1)
    if "approach_tolerance" in results:
        from app.report.figures import tolerance_per_angle
        figure = out / "figures" / "fig13_tolerance_per_angle.png"
        tolerance_per_angle(results["approach_tolerance"], str(figure))
        figures["fig13_tolerance_per_angle"] = figure
    report = {"quick": quick, "backend": backend, "seeds_per_task": seeds, "engine": engine_version(),
              "run_time_s": time.perf_counter() - start, "paper_rows": paper_rows(results),
              "tasks": task_summaries, "experiments": {n: _text(n, r) for n, r in results.items()},
              "figures": {n: str(p.relative_to(out)) for n, p in figures.items()}}
    (out / "report.json").write_text(json.dumps(report, indent=2, default=_jsonable) + "\n")
    write_markdown(report, out / "report.md")
    write_html(report, out, out / "report.html")
    return report


def _text(name: str, result: dict) -> str:
    return experiments.load(name).report(result)


def _jsonable(value):
    if isinstance(value, (set, tuple)):
        return list(value)
    return str(value)
