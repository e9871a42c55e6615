"""approach_tolerance (paper §IV-C-c, Fig. 13): how much vertical error the towel pick
tolerates at each approach angle, with the lateral compliance and without it.

Each cell is a `pick_towel` trial (a fresh process on the trial pool: local, or Ray with `--backend ray`) with
`approach_angle_deg`, `vertical_error_mm` and `lateral_compliance` set, over a few
seeds (towel pose and camera noise vary with the seed). A trial that jams (gripper-
table force above the task's 40 N limit, palm on the table) or drops the towel
fails. Per angle, `max_tolerated_mm` is the largest error e such that every error
from 0 to e was picked up in at least half of the seeds (None if 0 mm already fails).
"""
from __future__ import annotations

import argparse

import numpy as np

from app.cli_args import positive_int
from app.experiments.common import add_pool_arguments, new_figure, pool_options
from app.trials.batch import run_jobs
from app.trials.registry import TaskRef

DESCRIPTION = "Fig. 13: vertical-error tolerance of the towel pick per approach angle, compliance on/off"
PAPER = {"min_tolerated_mm_every_angle": 1.0, "largest_at_deg": 45,
         "note": "at least 1 mm at every angle 0-60 deg; largest at 45 deg, falling off either side"}
ANGLES = (0.0, 15.0, 30.0, 45.0, 60.0)
ERRORS = tuple(float(e) for e in range(0, 11))


def _numbers(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    if not values:
        raise argparse.ArgumentTypeError("give at least one number")
    return values



def add_arguments(parser) -> None:
    parser.add_argument("--angles", type=_numbers, default=ANGLES, help="approach angles, deg (0-60)")
    parser.add_argument("--errors", type=_numbers, default=ERRORS, help="vertical errors, mm (-60 to 15)")
    parser.add_argument("--seeds", type=positive_int, default=2, help="seeds per cell")
    add_pool_arguments(parser)
    parser.add_argument("--compliance", choices=("both", "on", "off"), default="both",
                        help="run with lateral compliance on, off, or both (default)")
    parser.add_argument("--friction-swap", choices=("on", "off"), default="on",
                        help="pads pressed through the towel take its friction (on, the task's default) or keep their own")


def run(args=None) -> dict:
    angles = getattr(args, "angles", ANGLES)
    errors = getattr(args, "errors", ERRORS)
    seeds = range(getattr(args, "seeds", 2))
    modes = {"both": (True, False), "on": (True,), "off": (False,)}[getattr(args, "compliance", "both")]
    for a in angles:
        if not 0.0 <= a <= 60.0:
            raise ValueError(f"approach angle {a:g} is outside 0-60 deg")
    swap = getattr(args, "friction_swap", "on") == "on"
    jobs = [(seed, {"approach_angle_deg": a, "vertical_error_mm": e, "lateral_compliance": on,
                    "pad_friction_swap": swap})
            for on in modes for a in angles for e in errors for seed in seeds]
    records = run_jobs(TaskRef("pick_towel"), "pick_towel", jobs, progress=True, **pool_options(args))
    result = {"paper": PAPER, "seeds": len(seeds), "errors_mm": list(errors), "pad_friction_swap": swap}
    for on in modes:
        mine = [r for r in records if r.conditions.get("lateral_compliance") == on]
        table = {}
        for a in angles:
            by_error = {}
            for e in errors:
                cell = [r for r in mine if r.conditions["approach_angle_deg"] == a
                        and r.conditions["vertical_error_mm"] == e]
                by_error[f"{e:g}"] = sum(r.success for r in cell) / max(len(cell), 1)
            table[f"{a:g}"] = {"max_tolerated_mm": _max_tolerated(by_error), "success_by_error": by_error,
                               "peak_table_force_n": float(np.median([r.metrics.get("peak_table_force_n", np.nan)
                                                                      for r in mine
                                                                      if r.conditions["approach_angle_deg"] == a]))}
        result["angles" if on else "without_compliance"] = table
    return result


def _max_tolerated(by_error: dict[str, float]) -> float | None:
    best = None
    for e in sorted(by_error, key=float):
        if float(e) < 0:
            continue
        if by_error[e] < 0.5:
            break
        best = float(e)
    return best


def report(result: dict) -> str:
    lines = [f"{result['seeds']} seed(s) per cell, pad friction swap {'on' if result.get('pad_friction_swap', True) else 'off'}; "
             "max tolerated vertical error (mm) per approach angle"]
    header = "angle (deg)   compliant   rigid    median table force compliant / rigid (N)"
    lines.append(header)
    compliant = result.get("angles", {})
    rigid = result.get("without_compliance", {})
    for angle in sorted(set(compliant) | set(rigid), key=float):
        c, r = compliant.get(angle, {}), rigid.get(angle, {})
        fmt = lambda v: "-" if v is None else f"{v:g}"  # noqa: E731
        lines.append(f"{angle:>11}   {fmt(c.get('max_tolerated_mm')):>9}   {fmt(r.get('max_tolerated_mm')):>5}"
                     f"    {c.get('peak_table_force_n', float('nan')):8.1f} / {r.get('peak_table_force_n', float('nan')):.1f}")
    lines.append(f"paper: {result['paper']['note']}")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    panels = [(key, title) for key, title in (("angles", "lateral compliance on"),
                                              ("without_compliance", "lateral compliance off")) if result.get(key)]
    fig, axes = new_figure(1, len(panels), (5.6 * len(panels), 4))
    for ax, (key, title) in zip(axes[0], panels):
        table = result[key]
        angles = sorted(table, key=float)
        errors = result["errors_mm"]
        grid = np.array([[table[a]["success_by_error"][f"{e:g}"] for e in errors] for a in angles])
        image = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", aspect="auto", origin="lower")
        ax.set(xticks=range(len(errors)), xticklabels=[f"{e:g}" for e in errors], yticks=range(len(angles)),
               yticklabels=angles, xlabel="vertical error (mm)", ylabel="approach angle (deg)", title=title)
        fig.colorbar(image, ax=ax, label="success rate")
        # The paper (Fig. 13): at least 1 mm tolerated at every angle, the most at 45 deg.
        label = dict(color="white", fontsize=7, bbox=dict(facecolor="black", alpha=0.35, lw=0, pad=1.5))
        if 1.0 in errors:
            x = errors.index(1.0) + 0.5
            ax.axvline(x, color="white", ls="--", lw=1.0)
            ax.text(x - 0.05, -0.45, "paper: up to here\nat every angle", ha="right", va="bottom", **label)
        if "45" in [f"{float(a):g}" for a in angles]:
            row = [f"{float(a):g}" for a in angles].index("45")
            ax.plot([len(errors) - 0.75], [row], marker="<", color="white", ms=7)
            ax.text(len(errors) - 0.95, row, "paper: largest tolerance", ha="right", va="center", **label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
