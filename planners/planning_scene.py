"""The planning view of an app scene: its arms (with grippers), table, torso, floor
and rigid props in a `CollisionWorld`, kept in step with the simulation, and its
fast mirror for planners' searches (`fast`, planners/fast_collision.py).

`sync()` (every motion calls it before planning) copies the simulated joint angles
(arms and fingers) and prop poses into the collision world, and adds the scene's
props that are new since the last sync; a plan then moves only the joints it plans.
The towel is not part of the model: it is soft and lies on the table, which is. A
free prop that one gripper holds (`Gripper.holds`: both fingers touch it) is
attached to that arm's flange while it is held, so plans carry it; one held by both
grippers stays put (neither arm alone may move it).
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
        self._add_new_props()
        # Reference posture: home, fingers at rest. What touches there always touches.
        for name, arm in scene.arms.items():
            self.world.set_joints(name, scene.home[name])
        self.world.allow_reference_contacts()
        self.fast = FastChecker(self.world)

    def _add_new_props(self) -> None:
        for name, prop in self.scene.props.items():
            if prop.planned and name not in self._props:
                self._props[name] = prop.body
                self.world.add_obstacle_copy(name, self.scene.world.cid, prop.body)
                if self.fast is not None:
                    self.fast.add_obstacle(name)

    def set_joints(self, arm: str, q) -> None:
        """Put an arm's planned joints at `q` in both checkers."""
        self.world.set_joints(arm, q)
        self.fast.set_joints(arm, q)

    def sync(self) -> None:
        """Copy the simulated robot joints (fingers included) and prop poses, add new
        props, and attach each prop held by one gripper to that arm."""
        sim = self.scene.world.cid
        self._add_new_props()
        for name in [n for n in self.world.attachments if n in self._props]:
            self.world.detach(name)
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
        for name, body in self._props.items():
            spec = self.scene.props[name].spec
            if spec is not None and spec.fixed:
                continue
            holders = [side for side, g in self.scene.grippers.items() if g.holds(body)]
            if len(holders) == 1:
                self.world.attach(name, name, holders[0], self.scene.arms[holders[0]].flange_link)

    def attached(self) -> dict[str, str]:
        """Props carried by an arm in the plans: name -> arm."""
        return {name: a.robot for name, a in self.world.attachments.items()}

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
