"""Every number the paper gives, beside ours, with an honest label.

Labels:
- `reproduced`: an independent measurement (nothing in the model was tuned to this
  number) that lands within the row's stated band;
- `not reproduced`: an independent measurement outside the band (the note says the
  likely reason);
- `calibrated`: a model constant was chosen to produce this number, so agreement
  shows only that the tuning holds;
- `model check`: the comparison is circular (the experiment measures the very law
  the model implements).
"""
from __future__ import annotations

from app.gripper.params import MassParams

LABELS = ("reproduced", "not reproduced", "calibrated", "model check")


def _row(quantity, paper, ours, label, command, note="", band=None):
    assert label in LABELS, label
    return {"quantity": quantity, "paper": paper, "ours": ours, "label": label, "command": command,
            "band": band, "note": note}


def _within(ours, paper, fraction: float) -> bool:
    return ours is not None and abs(ours - paper) <= fraction * abs(paper)


def paper_rows(results: dict[str, dict]) -> list[dict]:
    """Rows for the experiments in `results` (name -> the experiment's run() result)."""
    rows = [_row("gripper mass (kg)", 0.39, round(MassParams().total_kg, 3), "calibrated",
                 "app/gripper/params.py MassParams", "the link masses were set to add up to Table II's total")]
    r = results.get("grasp_force")
    if r:
        for place in ("proximal", "joint", "distal"):
            ours, paper = r[f"{place}_n"], r["paper"][f"{place}_n"]
            rows.append(_row(f"Power-mode blocked force at the {place} contact (N), Table II", paper,
                             round(ours, 2), "calibrated", "run.py experiment grasp_force",
                             f"the bellows' moment arms were chosen so that these land near Table II; "
                             f"{100 * (ours / paper - 1):+.0f}% off"))
    r = results.get("payload")
    if r:
        multiple = r["self_weight_multiple"]
        rows.append(_row("pull-out force with the lateral DOF, x self-weight (Fig. 7)", "> 25", round(multiple, 1),
                         "reproduced" if multiple > 25 else "not reproduced", "run.py experiment payload",
                         f"pulled at {r['angle_deg']:g} deg (the paper gives no direction); ours "
                         f"{r['with_lateral_n']:.1f} N vs the paper's 103.5 N: the model's Power grasp is weaker "
                         "(pad friction and moment arms are assumptions)", band="> 25"))
        best = r["largest_gain"]
        gain = 100 * best["gain"]
        rows.append(_row("pull-out gain from the lateral DOF (%), Fig. 7", 87.3, round(gain, 1),
                         "reproduced" if _within(gain, 87.3, 0.25) else "not reproduced",
                         "run.py experiment payload",
                         f"at {best['direction_deg']:g} deg, the largest of the swept pull directions (the paper "
                         f"gives none; at {r['angle_deg']:g} deg ours is "
                         f"{100 * (r['ratio'] - 1):+.0f}%)", band="+/-25%"))
    r = results.get("joint_fit")
    if r:
        for name, joint in r["joints"].items():
            rows.append(_row(f"{name} joint: RMSE of the linear pressure-angle fit (deg), Fig. 6",
                             r["paper"]["rmse_deg"][name], round(joint["rmse_deg"], 3), "model check",
                             "run.py experiment joint_fit",
                             "the model implements a linear law, so its fit error is an implementation check, "
                             "not comparable with the real gripper's"))
    r = results.get("tracking")
    if r:
        missed = r["first_untracked_hz"]
        rows.append(_row("pressure tracking bandwidth (Hz), Fig. 8", 5.0, round(r["max_tracked_hz"], 2), "calibrated",
                         "run.py experiment tracking",
                         "the valves' time constants and dead time were chosen to match Fig. 8"
                         + (f"; first missed wave at {missed:.2f} Hz" if missed else "")))
    r = results.get("tug_stress")
    if r:
        for key, quantity in (("both_vs_one_sided", "rod stress, both compliant / one side compliant"),
                              ("both_vs_none", "rod stress, both compliant / none compliant")):
            ours, paper = r["ratios"][key], r["paper"][key]
            rows.append(_row(f"{quantity}, Fig. 12", paper, round(ours, 3),
                             "reproduced" if _within(ours, paper, 0.25) else "not reproduced",
                             "run.py experiment tug_stress",
                             "independent: nothing was tuned to the tug-of-war"
                             + ("" if _within(ours, paper, 0.25) else
                                "; the rigid case is softer here than on the real robot (arm and grasp "
                                "compliance, a box-shaped pad contact)"), band="+/-25%"))
    r = results.get("approach_tolerance")
    if r and r.get("angles"):
        tolerated = {float(a): v["max_tolerated_mm"] for a, v in r["angles"].items()}
        values = [v if v is not None else -1.0 for v in tolerated.values()]
        low = min(values)
        rows.append(_row("vertical error tolerated at every approach angle (mm), Fig. 13", ">= 1",
                         None if low < 0 else low, "reproduced" if low >= 1 else "not reproduced",
                         "run.py experiment approach_tolerance",
                         "largest error picked up in at least half the seeds, from 0 mm up: " + ", ".join(
                             f"{a:g} deg {'none' if tolerated[a] is None else f'{tolerated[a]:g} mm'}"
                             for a in sorted(tolerated)) + f"; {r['seeds']} seed(s) a cell, errors "
                         f"{min(r['errors_mm']):g}-{max(r['errors_mm']):g} mm", band=">= 1"))
        best = max(values)
        at = sorted(a for a, v in zip(tolerated, values) if v == best)
        rows.append(_row("approach angle with the largest tolerance (deg), Fig. 13", 45,
                         ", ".join(f"{a:g}" for a in at), "reproduced" if 45.0 in at and len(at) < len(values)
                         else "not reproduced", "run.py experiment approach_tolerance",
                         "reproduced only if 45 deg is among the best and not all angles tie", band="45 among the best"))
    return rows
