"""tracking (paper Fig. 8): square-wave pressure references on both grippers, one
wave per interval: the paper's schedule first (intervals from 1.3 s down by 0.08 s
to the first below 0.2 s, 0.18 s = 5.6 Hz), then shorter and shorter (x0.85 per
wave) until a wave is no longer tracked, down to ~11 ms (~90 Hz) at most: the
experiment searches for the model's limit instead of stopping where the paper's
schedule does. A wave is one cycle (reference high for half the interval, low for
the other half); it is tracked when the measured (sensor) pressure comes within
`TOLERANCE_KPA` of the high and of the low reference during their halves.
`max_tracked_hz`: the highest frequency up to which every group tracked every wave;
`first_untracked_hz`: the first frequency some group missed (None if none did).
The limit rests on the valves' time constants and dead time in
app/gripper/params.py, which are assumptions (see there), not measurements.

Groups: 1 both grippers open and close together (middle and tip bellows);
2 both swing the same way; 3 they swing opposite ways (lateral pair, +/- half)."""
from __future__ import annotations

import numpy as np

from app.experiments.common import STAND_POSE, new_figure
from app.gripper.modes import Pressures
from app.gripper.stand import mount_on_stands
from app.sim.world import World
from app.spatial import Pose

DESCRIPTION = "Fig. 8: pressure tracking of square waves, shortened until a wave is missed"
PAPER = {"max_tracked_hz": 5.0, "first_interval_s": 1.3, "interval_step_s": 0.08, "last_interval_below_s": 0.2}
TOLERANCE_KPA = 3.0
HIGH_KPA = 100.0


SHRINK = 0.85             # beyond the paper's schedule, each wave this much shorter
SHORTEST_S = 0.01


def intervals() -> list[float]:
    """The whole schedule: the paper's, then the search to SHORTEST_S."""
    out, interval = [], 1.3
    while interval >= 0.2:
        out.append(round(interval, 4))
        interval -= 0.08
    out.append(round(interval, 4))        # 0.18 s: the paper's last
    while interval * SHRINK >= SHORTEST_S:
        interval *= SHRINK
        out.append(round(interval, 4))
    return out


PAPER_WAVES = 15   # 1.30, 1.22, ..., 0.26 and 0.18 s: every group runs at least these


def _refs(group: int, gripper_index: int, high: bool) -> tuple[float, float, float, float]:
    if group == 1:
        p = HIGH_KPA if high else 0.0
        return (p, p, 0.0, 0.0)
    sign = 1.0 if high else -1.0
    if group == 3 and gripper_index == 1:
        sign = -sign
    d = sign * HIGH_KPA
    return (0.0, 0.0, d / 2, -d / 2)


def run(args=None) -> dict:
    world = World()
    poses = {"left": STAND_POSE, "right": Pose((0.5, 0.0, 0.6), STAND_POSE.orientation)}
    grippers = list(mount_on_stands(world, poses, rng=np.random.default_rng(0)).values())
    board = grippers[0].system.board
    dt = world.config.physics_dt
    watched = [1, 2]  # per gripper, chambers of finger a to log: root_middle and root_pos
    groups = {}
    for group in (1, 2, 3):
        waves, trace = [], {"t": [], "reference": [], "measured": []}
        for k, interval in enumerate(intervals()):
            if k >= PAPER_WAVES and not waves[-1]["reached"]:
                break   # this group's limit is found
            start_s = world.sim_time
            reached = []
            for high in (True, False):
                for i, g in enumerate(grippers):
                    g.command(Pressures(_refs(group, i, high)))
                best = np.full((len(grippers), 2), np.inf)
                for _ in range(max(1, round(interval / 2 / dt))):
                    world.step()
                    for i, g in enumerate(grippers):
                        chambers = np.arange(g.chambers.start, g.chambers.stop)[watched]
                        error = np.abs(board.measured_kpa[chambers] - board.reference_kpa[chambers])
                        best[i] = np.minimum(best[i], error)
                    c = grippers[0].chambers.start + (1 if group == 1 else 2)
                    trace["t"].append(world.sim_time)
                    trace["reference"].append(float(board.reference_kpa[c]))
                    trace["measured"].append(float(board.measured_kpa[c]))
                relevant = best[:, 0] if group == 1 else best[:, 1]
                reached.append(bool(np.all(relevant < TOLERANCE_KPA)))
            waves.append({"interval_s": interval, "frequency_hz": 1.0 / interval, "reached": all(reached),
                          "start_s": start_s})
        groups[str(group)] = {"waves": waves, "trace": trace}
    world.close()
    first_miss = min(next((k for k, w in enumerate(g["waves"]) if not w["reached"]), len(g["waves"]))
                     for g in groups.values())
    schedule = intervals()
    max_hz = 1.0 / schedule[first_miss - 1] if first_miss > 0 else 0.0
    first_untracked = 1.0 / schedule[first_miss] if first_miss < min(len(g["waves"]) for g in groups.values()) \
        else None
    return {"groups": groups, "max_tracked_hz": max_hz, "first_untracked_hz": first_untracked,
            "tolerance_kpa": TOLERANCE_KPA, "paper": PAPER}


def report(result: dict) -> str:
    lines = ["interval (s)  freq (Hz)  group1  group2  group3"]
    rows = max(len(g["waves"]) for g in result["groups"].values())
    for i, interval in enumerate(intervals()[:rows]):
        marks = [("yes" if waves[i]["reached"] else "NO") if i < len(waves) else "-"
                 for waves in (result["groups"][g]["waves"] for g in ("1", "2", "3"))]
        lines.append(f"{interval:12.3f} {1 / interval:10.2f}  " + "  ".join(f"{m:>6}" for m in marks))
    untracked = result["first_untracked_hz"]
    lines.append(f"max tracked frequency: ours {result['max_tracked_hz']:.2f} Hz (first missed: "
                 f"{f'{untracked:.2f} Hz' if untracked else 'none down to 11 ms'}), "
                 f"paper {result['paper']['max_tracked_hz']:.1f} Hz (within {result['tolerance_kpa']} kPa); "
                 f"calibrated: the valves' time constants were chosen to match the paper's 5 Hz")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(3, 1, (11, 7.5))
    for ax, (group, data) in zip(axes[:, 0], result["groups"].items()):
        tr = data["trace"]
        starts = [w["start_s"] for w in data["waves"]]
        ax.plot(tr["t"], tr["reference"], "k--", lw=0.8, label="reference")
        ax.plot(tr["t"], tr["measured"], lw=0.8, label="measured")
        for k, wave in enumerate(data["waves"]):   # waves not tracked within the tolerance
            if not wave["reached"]:
                end = starts[k + 1] if k + 1 < len(starts) else tr["t"][-1]
                ax.axvspan(starts[k], end, color="C3", alpha=0.15, lw=0)
        paper_k = next(k for k, i in enumerate(intervals()) if 1.0 / i > result["paper"]["max_tracked_hz"])
        ax.axvline(starts[paper_k], color="C2", ls=":", lw=1.2, label="paper: tracked up to 5 Hz")
        ax.set(ylabel="chamber pressure (kPa)", title=f"group {group} (shaded: wave not tracked within "
                                                       f"{result['tolerance_kpa']:g} kPa)")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[-1, 0].set_xlabel("simulated time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
