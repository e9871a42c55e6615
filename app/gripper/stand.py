"""A gripper on a fixed test stand, as on the paper's bench (experiments, tests)."""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.gripper.calibration import active_params
from app.gripper.gripper import Gripper
from app.gripper.params import GripperParams
from app.gripper.system import GripperSystem
from app.gripper.urdf import STANDALONE_PATH, standalone_urdf
from app.sim.world import World
from app.spatial import Pose


def mount_on_stand(world: World, pose: Pose = Pose((0.0, 0.0, 0.5)), params: GripperParams | None = None,
                   rng: np.random.Generator | None = None) -> Gripper:
    """Load the gripper with its palm fixed at `pose` (the palm frame is the flange frame).
    `params`: default the active ones (`calibration.active_params`)."""
    return mount_on_stands(world, {"stand": pose}, params, rng)["stand"]


def mount_on_stands(world: World, poses: dict[str, Pose], params: GripperParams | None = None,
                    rng: np.random.Generator | None = None) -> dict[str, Gripper]:
    """Several grippers on fixed stands, driven by one control board."""
    params = params if params is not None else active_params()
    path = STANDALONE_PATH
    if params != GripperParams():  # non-default geometry: write its own file
        import tempfile
        handle = tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False)
        handle.write(standalone_urdf(params))
        handle.close()
        path = handle.name
    # Self-collision as on the arm: the two fingers meet instead of passing through.
    flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
    bodies = {name: p.loadURDF(str(path), pose.position, pose.orientation, useFixedBase=True, flags=flags,
                               physicsClientId=world.cid) for name, pose in poses.items()}
    return GripperSystem(world, bodies, params, rng).grippers
