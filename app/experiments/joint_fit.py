"""joint_fit (paper Fig. 6): pressure sweeps per joint of finger a (finger b held open,
out of its way), angles measured on the stand, a straight line fitted per joint. The model's torque law is linear in pressure, so
what bends our lines is gravity on the fingers, the trapped-air spring and contact
with joint limits; the paper's RMSE also carries its hardware's nonlinearity."""
from __future__ import annotations

import math

import numpy as np

from app.experiments.common import STAND_POSE, linear_fit, new_figure
from app.gripper.modes import Open, Pressures
from app.gripper.stand import mount_on_stand
from app.sim.world import World

DESCRIPTION = "Fig. 6: fit theta = k p + b per joint from pressure sweeps on the test stand"
PAPER = {"rmse_deg": {"tip": 5.151, "root_flexion": 1.202, "root_lateral": 2.122}}
SETTLE_S = 0.8


def sweeps() -> dict[str, tuple[np.ndarray, callable]]:
    """Per joint: the swept pressures (kPa) and the chamber references for one of them.
    The lateral joint is driven by the pair's difference, +/- half on each side."""
    return {
        "tip": (np.arange(0, 121, 10.0), lambda p: (p, 0, 0, 0)),
        "root_flexion": (np.arange(0, 121, 10.0), lambda p: (0, p, 0, 0)),
        "root_lateral": (np.arange(-100, 101, 10.0), lambda p: (0, 0, p / 2, -p / 2)),
    }


def run(args=None) -> dict:
    world = World()
    gripper = mount_on_stand(world, STAND_POSE, rng=np.random.default_rng(0))
    maps = gripper.maps
    joints = {}
    gripper.command(Open(finger="b"))  # out of the way: finger a sweeps its full range
    for joint, (pressures, chamber_refs) in sweeps().items():
        measured_p, angles = [], []
        for pressure in pressures:
            gripper.command(Pressures(chamber_refs(pressure), finger="a"))
            world.run_for(SETTLE_S)
            sensed = gripper.system.board.measured_kpa[gripper.chambers][:4]
            measured_p.append(sensed[2] - sensed[3] if joint == "root_lateral" else sensed[0 if joint == "tip" else 1])
            angles.append(math.degrees(gripper.joint_angles()[f"a_{joint}"]))
        k, b, rmse = linear_fit(measured_p, angles)
        joints[joint] = {"k": k, "b": b, "rmse_deg": rmse,
                         "model_k": math.degrees(maps[joint].k), "model_b": math.degrees(maps[joint].b),
                         "pressure_kpa": [float(v) for v in measured_p], "angle_deg": angles}
        gripper.command(Pressures((0, 0, 0, 0), finger="a"))
        world.run_for(SETTLE_S)
    world.close()
    return {"joints": joints, "units": {"k": "deg/kPa", "b": "deg"}, "paper": PAPER}


def report(result: dict) -> str:
    lines = ["joint          k (deg/kPa)  model k   b (deg)  RMSE ours  RMSE paper"]
    for name, j in result["joints"].items():
        lines.append(f"{name:<14} {j['k']:11.4f} {j['model_k']:9.4f} {j['b']:8.2f} {j['rmse_deg']:9.3f}"
                     f" {result['paper']['rmse_deg'][name]:11.3f}")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(1, 3, (12, 3.8))
    for ax, (name, j) in zip(axes[0], result["joints"].items()):
        p = np.array(j["pressure_kpa"])
        ax.plot(p, j["angle_deg"], "o", label="simulated")
        ax.plot(p, j["k"] * p + j["b"], "-", label=f"fit, RMSE {j['rmse_deg']:.2f} deg")
        ax.set(title=f"{name} (paper RMSE {result['paper']['rmse_deg'][name]} deg)", xlabel="pressure (kPa)",
               ylabel="angle (deg)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
