"""Figures the report draws in the paper's own form."""
from __future__ import annotations

import numpy as np

from app.experiments.common import new_figure


def tolerance_per_angle(result: dict, path: str) -> None:
    """Fig. 13's form: the largest vertical error tolerated at each approach angle,
    ours (compliant and rigid) beside what the paper states (>= 1 mm everywhere, most at 45 deg)."""
    fig, axes = new_figure(1, 1, (6.4, 4.0))
    ax = axes[0, 0]
    series = [(k, label) for k, label in (("angles", "ours, lateral compliance on"),
                                          ("without_compliance", "ours, lateral compliance off")) if result.get(k)]
    angles = sorted({float(a) for k, _ in series for a in result[k]})
    width = 0.8 / max(1, len(series))
    x = np.arange(len(angles))
    for i, (key, label) in enumerate(series):
        table = {float(a): v["max_tolerated_mm"] for a, v in result[key].items()}
        values = [table.get(a) if table.get(a) is not None else 0.0 for a in angles]
        ax.bar(x + (i - (len(series) - 1) / 2) * width, values, width, label=label)
    ax.axhline(1.0, color="k", ls="--", lw=1.0, label="paper: at least 1 mm at every angle")
    if 45.0 in angles:
        ax.annotate("paper: largest here", (angles.index(45.0), 1.0), xytext=(0, 28), textcoords="offset points",
                    ha="center", fontsize=8, arrowprops=dict(arrowstyle="->", lw=0.8))
    ax.set(xticks=x, xticklabels=[f"{a:g}" for a in angles], xlabel="approach angle (deg)",
           ylabel="largest vertical error tolerated (mm)",
           title=f"Fig. 13 form: {result['seeds']} seed(s) a cell, errors {min(result['errors_mm']):g}-"
                 f"{max(result['errors_mm']):g} mm")
    top = max([1.5] + [v["max_tolerated_mm"] or 0 for k, _ in series for v in result[k].values()])
    ax.set_ylim(0, top * 1.35)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
