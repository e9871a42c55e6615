"""The planning view of an app scene: its arms (with grippers), table, torso, floor
and rigid props in a `CollisionWorld`, kept in step with the simulation, and its
fast mirror for planners' searches (`fast`, planners/fast_collision.py).

`sync()` copies the simulated joint angles (arms and fingers) and prop poses into
the collision world; a plan then moves only the joints it plans. The towel is not
part of the model: it is soft and lies on the table, which is. A rigid object held
in a gripper is attached to that arm's flange (`attach_held`) so plans carry it.
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.arm.arm import ARM_LOAD_FLAGS
from planners.collision import ANY_LINK, CollisionWorld
from planners.fast_collision import FastChecker

GRIPPER_LINK_PREFIXES = ("palm", "a_", "b_")


class PlanningScene:
    def __init__(self, scene, margin_m: float = 0.002):
        self.scene = scene
        self.world = CollisionWorld(margin_m)
        sim = scene.world.cid
        for name, arm in scene.arms.items():
            prefixes = GRIPPER_LINK_PREFIXES if name in scene.grippers else ()
            self.world.add_robot(name, arm.body_urdf, arm.base, list(arm.spec.joint_names), prefixes, ARM_LOAD_FLAGS)
        for name, body in (("floor", scene.floor), ("table", scene.table), ("torso", scene.torso)):
            self.world.add_obstacle_copy(name, sim, body)
        self._props: dict[str, int] = {}
        self.fast: FastChecker | None = None  # built below, once the exact world is complete
        for body in scene.dynamic_bodies:
            self.add_prop(scene.prop_names.get(body, f"prop{body}"), body)
        # Reference posture: home, fingers at rest. What touches there always touches.
        for name, arm in scene.arms.items():
            self.world.set_joints(name, scene.home[name])
        self.world.allow_reference_contacts()
        self.fast = FastChecker(self.world)

    def add_prop(self, name: str, sim_body: int) -> None:
        self._props[name] = sim_body
        self.world.add_obstacle_copy(name, self.scene.world.cid, sim_body)
        if self.fast is not None:
            self.fast.add_obstacle(name)

    def set_joints(self, arm: str, q) -> None:
        """Put an arm's planned joints at `q` in both checkers."""
        self.world.set_joints(arm, q)
        self.fast.set_joints(arm, q)

    def sync(self) -> None:
        """Copy the simulated robot joints (fingers included) and prop poses."""
        sim = self.scene.world.cid
        for name, arm in self.scene.arms.items():
            robot = self.world.robots[name]
            states = p.getJointStates(arm.body, robot.all_joints, physicsClientId=sim)
            q = [s[0] for s in states]
            self.world.set_joints(name, q, which="all")
            self.fast.set_joints(name, q, which="all")
        for name, body in self._props.items():
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=sim)
            p.resetBasePositionAndOrientation(self.world.obstacles[name], pos, orn, physicsClientId=self.world.cid)
            self.fast.move_obstacle(name, pos, orn)

    def attach_held(self, prop_name: str, arm: str) -> None:
        self.world.attach(prop_name, prop_name, arm, self.scene.arms[arm].flange_link)

    def gripper_touching(self, arm: str, obstacle: str) -> frozenset:
        """An allowed-pair set letting `arm`'s gripper touch `obstacle` (a poke)."""
        robot = self.world.robots[arm]
        body = self.world.obstacles[obstacle]
        return frozenset((robot.body, link, body, ANY_LINK) for link in robot.gripper_links)

    def valid(self, configuration: dict[str, np.ndarray], allowed: frozenset = frozenset()) -> bool:
        return self.world.is_valid(configuration, allowed)


def planning_scene(scene) -> PlanningScene:
    """The scene's planning scene, built on first use."""
    if scene.planning is None:
        scene.planning = PlanningScene(scene)
    return scene.planning
