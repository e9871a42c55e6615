"""payload (paper Fig. 7): a ball held in Power mode is pulled with a force rising at
RATE_N_PER_S until it escapes: no finger touches it for three control periods running,
or it is GONE_M from where it was held. (Displacement alone is no escape: with the
lateral DOF free the fingers swing and carry the ball with them.)

The paper does not give the pull direction. We pull in the plane of the lateral
swing, at `--angle` degrees from the gripper axis (0: straight out of the palm, 90:
purely sideways), 45 by default, and sweep DIRECTIONS_DEG, reporting the direction
where the lateral DOF's gain is largest (`largest_gain`). Each
pull runs with the lateral DOF free and then pinned by a rigid limiter
(`Gripper.lock_lateral`, paper Fig. 7(a))."""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import pybullet as p
from tqdm import tqdm

from app.experiments.common import STAND_POSE, new_figure
from app.gripper.modes import Open, Power
from app.gripper.stand import mount_on_stand
from app.sim.world import World
from app.spatial import quat_to_matrix

DESCRIPTION = "Fig. 7: pull-out force of a Power-mode grasp, lateral DOF free vs blocked"
PAPER = {"with_lateral_n": 103.5, "without_lateral_n": 50.0, "ratio": 1.873, "self_weight_multiple": 25.0,
         "note": "paper: > 25 x 0.39 kg with lateral DOF; < 50 N and 53.5 N lower without; +87.3%"}
BALL_RADIUS_M = 0.025
BALL_MASS_KG = 0.05
BALL_FRICTION = 1.0
RATE_N_PER_S = 40.0
MAX_FORCE_N = 400.0
GONE_M = 0.10
SELF_WEIGHT_N = 0.39 * 9.81
DEFAULT_ANGLE_DEG = 45.0
DIRECTIONS_DEG = (0.0, 30.0, 45.0, 60.0, 90.0)


def _number_in(low: float, high: float):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number in [{low:g}, {high:g}]")
        return value
    return parse


def add_arguments(parser) -> None:
    parser.add_argument("--rate", type=_number_in(1.0, 1000.0), default=RATE_N_PER_S, help="force ramp, N/s")
    parser.add_argument("--angle", type=_number_in(0.0, 90.0), default=DEFAULT_ANGLE_DEG,
                        help="pull direction from the gripper axis towards +y, degrees (0-90)")


def pull_out(lateral_locked: bool, angle_deg: float = DEFAULT_ANGLE_DEG, rate: float = RATE_N_PER_S) -> dict:
    world = World()
    cid = world.cid
    gripper = mount_on_stand(world, STAND_POSE, rng=np.random.default_rng(0))
    if lateral_locked:
        gripper.lock_lateral(True)
    palm = gripper.palm_pose()
    rotation = quat_to_matrix(palm.orientation)
    g = gripper.params.geometry
    held_at = np.array(palm.position) + rotation @ np.array([0, 0, g.palm_size_m[2] + g.axis_offset_m + 0.045])
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=BALL_RADIUS_M, physicsClientId=cid)
    ball = p.createMultiBody(BALL_MASS_KG, shape, -1, held_at.tolist(), physicsClientId=cid)
    p.changeDynamics(ball, -1, lateralFriction=BALL_FRICTION, physicsClientId=cid)
    # Hold the ball in place while the fingers close, then let go of it.
    holder = p.createConstraint(ball, -1, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0], held_at.tolist(),
                                physicsClientId=cid)
    gripper.command(Open())
    world.run_for(0.5)
    gripper.command(Power(1.0))
    world.run_for(1.5)
    p.removeConstraint(holder, physicsClientId=cid)
    world.run_for(0.3)
    start = np.array(p.getBasePositionAndOrientation(ball, physicsClientId=cid)[0])
    a = math.radians(angle_deg)
    direction = rotation @ np.array([0.0, math.sin(a), math.cos(a)])
    force, escaped_at, trace = 0.0, None, {"force_n": [], "displacement_mm": []}
    untouched = 0
    while force < MAX_FORCE_N:
        for _ in range(world.config.steps_per_control):
            force += rate * world.config.physics_dt
            p.applyExternalForce(ball, -1, (force * direction).tolist(),
                                 p.getBasePositionAndOrientation(ball, physicsClientId=cid)[0], p.WORLD_FRAME,
                                 physicsClientId=cid)
            world.step()
        where = np.array(p.getBasePositionAndOrientation(ball, physicsClientId=cid)[0])
        moved = float(np.linalg.norm(where - start))
        trace["force_n"].append(force)
        trace["displacement_mm"].append(moved * 1000)
        untouched = 0 if p.getContactPoints(gripper.body, ball, physicsClientId=cid) else untouched + 1
        if moved > GONE_M or untouched >= 3:
            escaped_at = force
            break
    world.close()
    return {"escape_force_n": escaped_at if escaped_at is not None else MAX_FORCE_N,
            "escaped": escaped_at is not None, "trace": trace}


def run(args=None) -> dict:
    rate = getattr(args, "rate", RATE_N_PER_S)
    angle = getattr(args, "angle", DEFAULT_ANGLE_DEG)
    with tqdm(total=2 + 2 * len(DIRECTIONS_DEG), desc="payload", unit="pull", file=sys.stderr, disable=None,
              leave=False) as bar:
        def pull(locked, direction):
            result = pull_out(locked, direction, rate)
            bar.update(1)
            return result

        free, locked = pull(False, angle), pull(True, angle)
        with_n, without_n = free["escape_force_n"], locked["escape_force_n"]
        sweep = {}
        for direction in DIRECTIONS_DEG:
            sweep[f"{direction:g}"] = {"with_lateral_n": pull(False, direction)["escape_force_n"],
                                       "without_lateral_n": pull(True, direction)["escape_force_n"]}
    for v in sweep.values():
        v["gain"] = v["with_lateral_n"] / v["without_lateral_n"] - 1.0 if v["without_lateral_n"] else float("inf")
    best = max(sweep, key=lambda d: sweep[d]["gain"])
    return {"with_lateral_n": with_n, "without_lateral_n": without_n,
            "ratio": with_n / without_n if without_n else float("inf"),
            "self_weight_multiple": with_n / SELF_WEIGHT_N, "angle_deg": angle, "rate_n_per_s": rate,
            "by_direction_deg": sweep,
            # The paper gives no pull direction: the direction where the lateral DOF helps most.
            "largest_gain": {"direction_deg": float(best), "gain": sweep[best]["gain"]},
            "curves": {"with_lateral": free["trace"], "without_lateral": locked["trace"]}, "paper": PAPER}


def report(result: dict) -> str:
    paper = result["paper"]
    sweep = "\n".join(f"  {angle:>4} deg: free {v['with_lateral_n']:6.1f} N, blocked {v['without_lateral_n']:6.1f} N, "
                      f"gain {100 * v['gain']:+.0f}%" for angle, v in result["by_direction_deg"].items())
    best = result["largest_gain"]
    return (f"pull at {result['angle_deg']:g} deg from the gripper axis\n"
            f"                      ours      paper\n"
            f"pull-out, lateral free    {result['with_lateral_n']:7.1f} N  {paper['with_lateral_n']:7.1f} N\n"
            f"pull-out, lateral blocked {result['without_lateral_n']:7.1f} N  < {paper['without_lateral_n']:.0f} N\n"
            f"ratio free / blocked      {result['ratio']:7.2f}    {paper['ratio']:7.2f}\n"
            f"x self-weight (0.39 kg)   {result['self_weight_multiple']:7.1f}    > {paper['self_weight_multiple']:.0f}\n"
            f"by pull direction:\n{sweep}\n"
            f"largest gain from the lateral DOF: {100 * best['gain']:+.0f}% at {best['direction_deg']:g} deg "
            f"(paper +{100 * (paper['ratio'] - 1):.1f}%, direction not given)")


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(1, 2, (11, 4))
    ax = axes[0, 0]
    for name, curve in result["curves"].items():
        ax.plot(curve["force_n"], curve["displacement_mm"], label=name.replace("_", " "))
    ax.axhline(GONE_M * 1000, color="k", lw=0.8, ls="--")
    ax.text(0.01, GONE_M * 1000, " pulled out (the run stops here)", va="bottom", fontsize=7,
            transform=ax.get_yaxis_transform())
    ax.set(xlabel="pulling force (N)", ylabel="ball displacement (mm)", ylim=(0, GONE_M * 1000 * 1.08),
           title=f"Pull-out at {result['angle_deg']:g} deg (Fig. 7)")
    ax.legend(loc="center left", fontsize=8)
    ax = axes[0, 1]
    angles = [float(a) for a in result["by_direction_deg"]]
    for key, label in (("with_lateral_n", "lateral free"), ("without_lateral_n", "lateral blocked")):
        ax.plot(angles, [v[key] for v in result["by_direction_deg"].values()], "o-", label=label)
    ax.axhline(result["paper"]["with_lateral_n"], color="C0", ls=":", lw=0.8, label="paper, free")
    ax.axhline(result["paper"]["without_lateral_n"], color="C1", ls=":", lw=0.8, label="paper, blocked")
    ax.set(xlabel="pull direction from gripper axis (deg)", ylabel="pull-out force (N)", title="By direction")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
