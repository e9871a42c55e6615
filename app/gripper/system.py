"""All grippers of a scene on one pneumatic control board.

The paper's board (Fig. 3(h)) drives both grippers; so does ours, which also lets
the per-step work (pressures, torque law) run as one vectorised pass for all 16
chambers and 12 finger joints: this hook runs before every physics step.
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.gripper.actuation import Actuation
from app.gripper.gripper import Gripper
from app.gripper.params import CHAMBERS_PER_FINGER, FINGERS, JOINTS_PER_FINGER, LARGE_BELLOW, GripperParams
from app.gripper.pneumatics import ControlBoard
from app.sim.world import World

CHAMBERS_PER_GRIPPER = len(FINGERS) * len(CHAMBERS_PER_FINGER)
JOINTS_PER_GRIPPER = len(FINGERS) * len(JOINTS_PER_FINGER)


class GripperSystem:
    def __init__(self, world: World, bodies: dict[str, int], params: GripperParams = GripperParams(),
                 rng: np.random.Generator | None = None):
        """`bodies`: gripper name -> the body carrying it (its links named as in urdf.py)."""
        self.world = world
        self.params = params
        self.actuation = Actuation(params, n_grippers=len(bodies))
        reference_volume = LARGE_BELLOW.area_m2 * LARGE_BELLOW.length_m + LARGE_BELLOW.dead_volume_m3
        nominal_volumes = self.actuation.chamber_volumes(self.actuation.rest)
        self.board = ControlBoard(params.pneumatics, nominal_volumes, reference_volume,
                                  world.config.physics_dt, rng if rng is not None else np.random.default_rng(0))
        self.grippers: dict[str, Gripper] = {}
        for i, (name, body) in enumerate(bodies.items()):
            chambers = slice(i * CHAMBERS_PER_GRIPPER, (i + 1) * CHAMBERS_PER_GRIPPER)
            joints = slice(i * JOINTS_PER_GRIPPER, (i + 1) * JOINTS_PER_GRIPPER)
            self.grippers[name] = Gripper(self, name, body, chambers, joints)
        self._bodies = [(g.body, g.joints) for g in self.grippers.values()]
        self.torques = np.zeros(JOINTS_PER_GRIPPER * len(bodies))
        world.add_step_hook(self.step)

    def step(self) -> None:
        cid = self.world.cid
        states = [s for body, joints in self._bodies
                  for s in p.getJointStates(body, joints, physicsClientId=cid)]
        q = np.array([s[0] for s in states])
        qdot = np.array([s[1] for s in states])
        pressures = self.board.step(self.actuation.chamber_volumes(q))
        self.torques = torques = self.actuation.torques(pressures, q, qdot)
        n = JOINTS_PER_GRIPPER
        for i, (body, joints) in enumerate(self._bodies):
            p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=torques[i * n:(i + 1) * n].tolist(),
                                        physicsClientId=cid)
