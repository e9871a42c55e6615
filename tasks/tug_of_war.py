"""tug_of_war: both grippers hold a rod with a force/torque sensor between its halves;
the left arm then moves 1 cm outward along the rod in 1 mm steps while the right only
clamps (paper §IV-C-b, Fig. 12). The sensor's axial force is recorded at each step.

`lateral_compliance` says which grippers keep their lateral DOF (the rest are pinned
by the rigid limiter, `Gripper.lock_lateral`): the rod runs along both grippers'
lateral swing direction, so a free lateral DOF lets the fingers follow the pull.
Success: the rod is still held by both grippers and has not dropped.
"""
import py_trees
import pybullet as p
from py_trees.common import ParallelPolicy, Status

from app.behaviours import MoveBothArms, MoveBothLinear, MoveLinear, SetGripperMode, WaitSim
from app.gripper.modes import AbAd, Open
from app.sim.props import SensorRod, rod_axial_force
from app.scene import FLANGE_DOWN
from app.spatial import Pose
from app.task_api import Condition, Task, Verdict

SETTINGS = ("both", "puller_only", "receiver_only", "none")
ROD_CENTRE = (0.45, 0.0)
ROD_HEIGHT_M = 0.20          # above the table, held in place until both grippers have it
GRASP_Y_M = 0.10             # each gripper grasps this far from the rod's middle
ROD_IN_FINGERS_M = 0.010     # the rod sits this far above the tool centre: mid distal pads
# Ab/Ad with the root fully closing and the tips nearly straight: the distal pads close
# on the 2 cm rod. (In Power the tip bellows curl the fingertips past the rod until they
# meet each other, and the squeeze goes into the fingers instead of the rod.)
ROD_GRASP = AbAd(root_flexion_deg=70.0, lateral_deg=0.0, tip_deg=10.0)
PULL_STEPS, STEP_M = 10, 0.001


class RecordRodForce(py_trees.behaviour.Behaviour):
    """Appends (left tool displacement along +y in mm, sensor axial force in N)."""

    def __init__(self, name, scene, rod, log, start):
        super().__init__(name)
        self.scene, self.rod, self.log, self.start = scene, rod, log, start

    def update(self):
        moved = self.scene.arms["left"].tcp_pose().position[1] - self.start["y"]
        self.log.append((1000.0 * moved, rod_axial_force(self.scene.world.cid, self.rod)))
        return Status.SUCCESS


class ReleaseRod(py_trees.behaviour.Behaviour):
    def __init__(self, name, task):
        super().__init__(name)
        self.task = task

    def update(self):
        p.removeConstraint(self.task.holder, physicsClientId=self.task.cid)
        self.task.start["y"] = self.task.scene.arms["left"].tcp_pose().position[1]
        return Status.SUCCESS


class TugOfWar(Task):
    name = "tug_of_war"
    description = "Both grippers hold a sensor rod; the left arm pulls 1 cm outward; axial force recorded."
    conditions = (
        Condition("lateral_compliance", "both", choices=SETTINGS, doc="which grippers keep their lateral DOF"),
        Condition("rod_x_offset_m", 0.0, -0.01, 0.01, "m", randomise=True, doc="rod placement error, world x"),
    )
    time_limit_s = 25.0

    def setup(self, ctx):
        scene, cid = ctx.scene, ctx.world.cid
        self.scene, self.cid, self.curve, self.start = scene, cid, [], {"y": 0.0}
        z = scene.table_top_z + ROD_HEIGHT_M
        centre = (ROD_CENTRE[0] + ctx.conditions["rod_x_offset_m"], ROD_CENTRE[1], z)
        self.rod = scene.add_prop("rod", SensorRod(), centre)
        self.holder = p.createConstraint(self.rod.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                         p.getBasePositionAndOrientation(self.rod.body, physicsClientId=cid)[0],
                                         physicsClientId=cid)
        self.rod_z = z
        setting = ctx.conditions["lateral_compliance"]
        free = {"both": ("left", "right"), "puller_only": ("left",), "receiver_only": ("right",), "none": ()}[setting]
        for side, gripper in scene.grippers.items():
            gripper.lock_lateral(side not in free)

    def build_tree(self, ctx):
        scene = ctx.scene
        x = ROD_CENTRE[0] + ctx.conditions["rod_x_offset_m"]

        def tcp(side, above):
            y = GRASP_Y_M if side == "left" else -GRASP_Y_M
            return Pose((x, y, self.rod_z - ROD_IN_FINGERS_M + above), FLANGE_DOWN)

        both = lambda name, make: py_trees.composites.Parallel(  # noqa: E731
            name, policy=ParallelPolicy.SuccessOnAll(), children=[make(s) for s in ("left", "right")])
        pull = []
        for i in range(PULL_STEPS):
            pull += [MoveLinear(f"pull {i + 1} mm", scene, "left", (0.0, STEP_M, 0.0), may_touch=("rod",),
                                speed_scale=0.05),
                     WaitSim(f"settle {i + 1}", scene.world, 0.3),
                     RecordRodForce(f"read {i + 1}", scene, self.rod, self.curve, self.start)]
        return py_trees.composites.Sequence("tug of war", memory=True, children=[
            both("open", lambda s: SetGripperMode(f"open {s}", scene.grippers[s], Open())),
            MoveBothArms("above the rod", scene, {s: tcp(s, 0.08) for s in ("left", "right")}, frame="tcp"),
            MoveBothLinear("down to the rod", scene, {"left": (0, 0, -0.08), "right": (0, 0, -0.08)},
                           speed_scale=0.1),
            both("grasp", lambda s: SetGripperMode(f"grasp {s}", scene.grippers[s], ROD_GRASP)),
            WaitSim("squeeze", scene.world, 0.5),
            ReleaseRod("let the rod go", self),
            WaitSim("rest", scene.world, 0.5),
            RecordRodForce("read 0", scene, self.rod, self.curve, self.start),
            py_trees.composites.Sequence("pull 1 cm", memory=True, children=pull),
        ])

    def judge(self, ctx):
        cid = ctx.world.cid
        held = {side: g.holds(self.rod) for side, g in ctx.scene.grippers.items()}
        z = p.getBasePositionAndOrientation(self.rod.body, physicsClientId=cid)[0][2]
        forces = [abs(f) for _, f in self.curve]
        metrics = {"peak_force_n": max(forces) if forces else float("nan"),
                   "final_force_n": forces[-1] if forces else float("nan"),
                   "pull_mm": self.curve[-1][0] if self.curve else 0.0,
                   "rod_drop_mm": 1000.0 * (self.rod_z - z)}
        for i, (d, f) in enumerate(self.curve):
            metrics[f"force_{i}_n"] = f
            metrics[f"displacement_{i}_mm"] = d
        return Verdict(all(held.values()) and abs(self.rod_z - z) < 0.02, metrics)
