"""grasp_force (paper Table II): blocked grasp force of one finger in Power mode at
three contact places. A fixed 10 mm sensor rod, its axis along y_G, is placed where
the finger first meets it with the root flexed by CONTACT_FLEXION_DEG: at the middle
of the proximal pad, at the joint end of the proximal pad (a rod on the PIP axis
itself is also grabbed by the distal link curling round it, which adds the tip
bellow's force at an ~8 mm lever), and at the middle of the distal pad. The reading
is the rod's total contact normal force once the pressures have settled, averaged
over the last 0.25 s, with its split by finger link; the other finger is held open."""
from __future__ import annotations

import math

import numpy as np
import pybullet as p

from app.experiments.common import STAND_POSE, new_figure
from app.gripper.modes import Open, Power
from app.gripper.stand import mount_on_stand
from app.sim.world import World
from app.spatial import quat_to_matrix, rpy_to_quat

DESCRIPTION = "Table II: blocked Power-mode grasp force at proximal, joint and distal contact"
PAPER = {"proximal_n": 84.04, "joint_n": 35.73, "distal_n": 19.87}
CONTACT_FLEXION_DEG = 10.0
ROD_RADIUS_M = 0.005
SETTLE_S, AVERAGE_S = 1.5, 0.25


def _contact_point(gripper, place: str) -> np.ndarray:
    """Rod centre in the gripper frame for finger a at the contact flexion."""
    g = gripper.params.geometry
    a = math.radians(CONTACT_FLEXION_DEG)
    surface = g.link_depth_m / 2 + g.pad_thickness_m
    root = np.array([-g.finger_root_x_m, 0.0, g.palm_size_m[2] + g.axis_offset_m])
    along, normal = np.array([math.sin(a), 0, math.cos(a)]), np.array([math.cos(a), 0, -math.sin(a)])
    at = {"proximal": sum(g.proximal_pad_span) / 2 * g.proximal_length_m,
          "joint": g.proximal_pad_span[1] * g.proximal_length_m - ROD_RADIUS_M,
          # distal pad centre with the tip straight: the rod stops the finger there first
          "distal": g.proximal_length_m + sum(g.distal_pad_span) / 2 * g.distal_length_m}[place]
    return root + along * at + normal * (surface + ROD_RADIUS_M)


def measure(place: str) -> tuple[float, dict[str, float]]:
    world = World()
    gripper = mount_on_stand(world, STAND_POSE, rng=np.random.default_rng(0))
    palm = gripper.palm_pose()
    rotation = quat_to_matrix(palm.orientation)
    centre = np.array(palm.position) + rotation @ _contact_point(gripper, place)
    rod_orientation = p.multiplyTransforms([0, 0, 0], palm.orientation, [0, 0, 0], rpy_to_quat(math.pi / 2, 0, 0))[1]
    cid = world.cid
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=ROD_RADIUS_M, height=0.05, physicsClientId=cid)
    rod = p.createMultiBody(0, shape, -1, centre.tolist(), rod_orientation, physicsClientId=cid)
    gripper.command(Power(1.0))
    gripper.command(Open(finger="b"))
    world.run_for(SETTLE_S)
    names = {link: name for name, link in gripper.link_ids.items()}
    readings, by_link = [], {}
    periods = round(AVERAGE_S / world.config.control_dt)
    for _ in range(periods):
        world.step_control_period()
        contacts = p.getContactPoints(gripper.body, rod, physicsClientId=cid)
        readings.append(sum(c[9] for c in contacts))
        for c in contacts:
            by_link[names.get(c[3], "palm")] = by_link.get(names.get(c[3], "palm"), 0.0) + c[9] / periods
    world.close()
    return float(np.mean(readings)), by_link


def run(args=None) -> dict:
    result, split = {}, {}
    for place in ("proximal", "joint", "distal"):
        result[f"{place}_n"], split[place] = measure(place)
    result["by_link_n"] = split
    result["contact_flexion_deg"] = CONTACT_FLEXION_DEG
    result["paper"] = PAPER
    return result


def report(result: dict) -> str:
    lines = ["contact    ours (N)  paper (N)  ours/paper"]
    for place in ("proximal", "joint", "distal"):
        ours, paper = result[f"{place}_n"], result["paper"][f"{place}_n"]
        lines.append(f"{place:<9} {ours:9.2f} {paper:10.2f} {ours / paper:11.2f}")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    fig, axes = new_figure(1, 1, (5.5, 3.8))
    ax = axes[0, 0]
    places = ["proximal", "joint", "distal"]
    x = np.arange(3)
    ax.bar(x - 0.2, [result[f"{k}_n"] for k in places], 0.4, label="simulated")
    ax.bar(x + 0.2, [result["paper"][f"{k}_n"] for k in places], 0.4, label="paper (Table II)")
    ax.set(xticks=x, xticklabels=places, ylabel="blocked grasp force (N)", title="Power mode grasp force")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
