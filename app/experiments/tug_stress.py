"""tug_stress (paper §IV-C-b, Fig. 12): the rod's axial force as the left arm pulls 1 cm,
for the four lateral-compliance settings, from `tug_of_war` trials on the trial pool (local or Ray).
Ratios as the paper gives them: the peak force with both ends compliant over the
one-sided peak (the mean of puller-only and receiver-only), and over no compliance."""
from __future__ import annotations

import numpy as np

from app.cli_args import positive_int
from app.experiments.common import add_pool_arguments, new_figure, pool_options
from app.trials.batch import run_jobs
from app.trials.registry import TaskRef

DESCRIPTION = "Fig. 12: rod force vs pull displacement for the four lateral-compliance settings"
PAPER = {"both_vs_one_sided": 0.472, "both_vs_none": 0.106}
SETTINGS = ("both", "puller_only", "receiver_only", "none")


def add_arguments(parser) -> None:
    parser.add_argument("--seeds", type=positive_int, default=1, help="trials per setting (rod placement varies)")
    add_pool_arguments(parser)


def run(args=None) -> dict:
    seeds = range(getattr(args, "seeds", 1))
    jobs = [(seed, {"lateral_compliance": setting}) for setting in SETTINGS for seed in seeds]
    records = run_jobs(TaskRef("tug_of_war"), "tug_of_war", jobs, progress=True, **pool_options(args))
    peaks, curves, held = {}, {}, {}
    for setting in SETTINGS:
        mine = [r for r in records if r.conditions.get("lateral_compliance") == setting]
        peaks[setting] = float(np.mean([r.metrics.get("peak_force_n", np.nan) for r in mine]))
        held[setting] = sum(r.success for r in mine) / max(len(mine), 1)
        first = mine[0].metrics if mine else {}
        steps = sorted(int(k.split("_")[1]) for k in first if k.startswith("force_"))
        curves[setting] = {"displacement_mm": [first[f"displacement_{i}_mm"] for i in steps],
                           "force_n": [first[f"force_{i}_n"] for i in steps]}
    one_sided = (peaks["puller_only"] + peaks["receiver_only"]) / 2
    return {"peak_force_n": peaks, "held_fraction": held,
            "ratios": {"both_vs_one_sided": peaks["both"] / one_sided, "both_vs_none": peaks["both"] / peaks["none"]},
            "curves": curves, "errors": [r.error for r in records if r.error], "paper": PAPER}


def report(result: dict) -> str:
    lines = ["setting         peak axial force (N)   rod still held"]
    for setting in SETTINGS:
        lines.append(f"{setting:<15} {result['peak_force_n'][setting]:20.2f}   {100 * result['held_fraction'][setting]:6.0f}%")
    r, paper = result["ratios"], result["paper"]
    lines.append(f"both / one-sided: ours {100 * r['both_vs_one_sided']:.1f}%, paper {100 * paper['both_vs_one_sided']:.1f}%")
    lines.append(f"both / none:      ours {100 * r['both_vs_none']:.1f}%, paper {100 * paper['both_vs_none']:.1f}%")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(1, 1, (6.4, 4.2))
    ax = axes[0, 0]
    for setting, curve in result["curves"].items():
        ax.plot(curve["displacement_mm"], np.abs(curve["force_n"]), "o-", label=setting.replace("_", " "))
    ax.set(xlabel="pulling displacement (mm)", ylabel="axial force in the rod (N)",
           title="Tug-of-war on a sensor rod (Fig. 12)")
    r, paper = result["ratios"], result["paper"]
    text = (f"peak both / one-sided: ours {r['both_vs_one_sided']:.2f}, paper {paper['both_vs_one_sided']:.3f}\n"
            f"peak both / none: ours {r['both_vs_none']:.2f}, paper {paper['both_vs_none']:.3f}")
    ax.text(0.30, 0.52, text,
            transform=ax.transAxes, va="center", fontsize=8, bbox=dict(facecolor="white", alpha=0.8, lw=0))
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
