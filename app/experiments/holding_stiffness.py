"""holding_stiffness: each joint's stiffness in Holding vs regulated vs vented mode,
measured by small pushes on a gripper on the test stand (paper §III-A-a: Holding
"keeps the fingers' posture by the trapped air").

Finger a is posed by an Ab/Ad command (root flexion, lateral and tip at 20, 10 and
20 deg) and left in one of three modes: `regulated` (the board keeps the chambers at
their references), `holding` (every valve shut after reaching the posture: trapped
air) or `vented` (every chamber open to the atmosphere, so it sits near rest). A
small force at its fingertip, constant for PUSH_S, first across the closing plane
(along y_G: loads root_lateral) and then along the closing direction (x_G: loads
root_flexion and tip), deflects the joints. A joint's stiffness is the change in the
torque the model applies to it (bellows' pressures x moment arms, bellow and hinge
springs: `Gripper.torques`) over the change in its angle, between the settled
unloaded and loaded states: K = -dtau/dq, N m/rad. The pushes are small (0.3 N,
a few degrees), so K is the local slope.

What to expect from the model: regulated and vented leave each joint with its bellow
and hinge stiffness (app/gripper/params.py `JointParams`, an assumption); Holding adds
the trapped air's spring, n p A^2 r^2 / V (V: the bellow's volume plus tubing, an
assumption too), so Holding is stiffer, and less so the more air is trapped. Nothing
in the paper measures these: a model check.
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.experiments.common import STAND_POSE, new_figure
from app.gripper.modes import AbAd, Holding, Vent
from app.gripper.stand import mount_on_stand
from app.sim.world import World
from app.spatial import quat_to_matrix

DESCRIPTION = "Joint stiffness in Holding vs regulated vs vented mode, by small fingertip pushes"
PAPER = {"note": "not measured in the paper: Holding keeps the posture by trapped air (§III-A-a)"}
POSTURE = AbAd(root_flexion_deg=20.0, lateral_deg=10.0, tip_deg=20.0, finger="a")
PUSH_N = 0.3
SETTLE_S, PUSH_S = 1.5, 1.5
MODES = ("holding", "regulated", "vented")
JOINTS = ("tip", "root_flexion", "root_lateral")


def _settled_state(world, gripper, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and applied torques of finger a, averaged over the last 0.2 s."""
    q, tau = [], []
    steps = int(round(seconds / world.config.physics_dt))
    for k in range(steps):
        world.step()
        if k >= steps - int(round(0.2 / world.config.physics_dt)):
            angles = gripper.joint_angles()
            q.append([angles[f"a_{j}"] for j in JOINTS])
            tau.append([gripper.torques[gripper.joint_names.index(f"a_{j}")] for j in JOINTS])
    return np.mean(q, axis=0), np.mean(tau, axis=0)


def measure(mode: str, extra_volume_m3: float = 0.0) -> dict[str, float]:
    """Stiffness per joint (N m/rad) of finger a in one mode; `extra_volume_m3` adds
    trapped volume to every chamber (a longer tube), which softens the air spring."""
    world = World()
    gripper = mount_on_stand(world, STAND_POSE, rng=np.random.default_rng(0))
    gripper.system.actuation.dead_volumes = gripper.system.actuation.dead_volumes + extra_volume_m3
    gripper.command(POSTURE)
    world.run_for(SETTLE_S)
    if mode == "holding":
        gripper.command(Holding())
    elif mode == "vented":
        gripper.command(Vent())
    push = {"force": None}

    def apply_push():
        if push["force"] is not None:
            p.applyExternalForce(gripper.body, gripper.distal_links["a"], push["force"].tolist(),
                                 gripper.fingertip_world("a").tolist(), p.WORLD_FRAME, physicsClientId=world.cid)

    world.add_step_hook(apply_push)
    axes = quat_to_matrix(gripper.palm_pose().orientation)
    stiffness = {}
    for joints, direction in ((("root_lateral",), axes[:, 1]), (("root_flexion", "tip"), axes[:, 0])):
        push["force"] = None
        q0, tau0 = _settled_state(world, gripper, SETTLE_S)
        push["force"] = PUSH_N * direction
        q1, tau1 = _settled_state(world, gripper, PUSH_S)
        for j in joints:
            i = JOINTS.index(j)
            dq = q1[i] - q0[i]
            stiffness[j] = float(-(tau1[i] - tau0[i]) / dq) if abs(dq) > 1e-5 else float("nan")
    world.close()
    return stiffness


def run(args=None) -> dict:
    by_mode = {mode: measure(mode) for mode in MODES}
    return {"joints": {j: {mode: by_mode[mode][j] for mode in MODES} for j in JOINTS}, "push_n": PUSH_N,
            "posture_deg": {"root_flexion": POSTURE.root_flexion_deg, "root_lateral": POSTURE.lateral_deg,
                            "tip": POSTURE.tip_deg}, "paper": PAPER, "label": "model check"}


def report(result: dict) -> str:
    lines = [f"joint stiffness, N m/rad (fingertip push {result['push_n']:g} N)",
             f"{'joint':<13}" + "".join(f"{m:>11}" for m in MODES)]
    for j, by_mode in result["joints"].items():
        lines.append(f"{j:<13}" + "".join(f"{by_mode[m]:11.3f}" for m in MODES))
    lines.append(f"paper: {result['paper']['note']}; a model check of the air spring, not a reproduction")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(1, 1, (6.4, 4.0))
    ax = axes[0, 0]
    x = np.arange(len(JOINTS))
    for k, mode in enumerate(MODES):
        ax.bar(x + (k - 1) * 0.27, [result["joints"][j][mode] for j in JOINTS], 0.27, label=mode)
    ax.set(xticks=x, xticklabels=[j.replace("_", " ") for j in JOINTS], ylabel="joint stiffness (N m/rad)",
           title="Stiffness by mode (small fingertip pushes)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
