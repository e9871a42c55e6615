"""The dual-arm table scene, assembled from a config dataclass: the layer above the
physics ground (app/sim), the arms (app/arm) and the grippers (app/gripper).

World frame: x points from the robot towards the table, z up, origin on the floor
under the torso. Two arms stand upright on the torso's shoulders at y = +/-0.25 m,
0.05 m above the table top, facing +x; the table centre is 0.45 m in front, so each
flange reaches the whole middle of the table. The head camera sits above the torso
looking down at the table centre.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from app.arm.arm import Arm
from app.arm.spec import ArmSpec
from app.gripper.bellow_visuals import BellowVisuals
from app.gripper.calibration import active_params
from app.gripper.gripper import Gripper
from app.gripper.system import GripperSystem
from app.gripper.layer_pinch import LayerPinch, PinchRule
from app.gripper.params import GripperParams
from app.gripper.urdf import arm_with_gripper_urdf
from app.sim.camera import CameraConfig, RGBDCamera
from app.sim.props import Prop, PropSpec
from app.sim.towel import Towel, TowelConfig
from app.sim.towel_rest import RestRule, TowelRest
from app.sim.world import World
from app.spatial import Pose, rpy_to_quat

# Flange pointing straight down (its z axis along world -z), x axis along world +x.
FLANGE_DOWN = rpy_to_quat(np.pi, 0.0, 0.0)


@dataclass(frozen=True)
class TableConfig:
    centre_xy: tuple[float, float] = (0.45, 0.0)
    size_xy: tuple[float, float] = (0.60, 0.90)
    height_m: float = 0.75       # top surface above the floor
    thickness_m: float = 0.04
    friction: float = 0.6
    rgba: tuple[float, float, float, float] = (0.78, 0.72, 0.62, 1.0)  # light wood, far from the towel's blue


@dataclass(frozen=True)
class ArmMount:
    name: str
    base_position: tuple[float, float, float]
    base_yaw_rad: float = 0.0
    # Where the flange waits at the start of a trial (pointing down).
    home_flange_position: tuple[float, float, float] = (0.30, 0.0, 1.10)


@dataclass(frozen=True)
class SceneConfig:
    table: TableConfig = TableConfig()
    # Torso box footprint behind the arms, from the floor up to the shoulder height.
    torso_x_range: tuple[float, float] = (-0.30, 0.08)
    torso_half_width_m: float = 0.38
    shoulder_height_m: float = 0.80
    arms: tuple[ArmMount, ...] = (
        ArmMount("left", (0.0, 0.25, 0.80), home_flange_position=(0.30, 0.25, 1.10)),
        ArmMount("right", (0.0, -0.25, 0.80), home_flange_position=(0.30, -0.25, 1.10)),
    )
    arm_spec: ArmSpec = ArmSpec()
    # A BHG-6 on each flange; None builds bare arms (flange-only scenes, benchmarks).
    # The active parameters (defaults, or a calibrated file given with --params).
    gripper: GripperParams | None = field(default_factory=active_params)
    show_bellows: bool = True  # the paper's five-sphere bellows, when someone watches (GUI, video)
    towel: TowelConfig | None = None  # a towel on the table, settled before the task starts
    pinch_rule: PinchRule = PinchRule()  # the towel pinch's thresholds (app/gripper/layer_pinch.py)
    towel_rest: RestRule | None = RestRule()  # a still towel with nothing near sleeps (None: never)
    camera: CameraConfig = CameraConfig()


@dataclass
class Scene:
    world: World
    config: SceneConfig
    floor: int
    table: int
    torso: int
    arms: dict[str, Arm]
    grippers: dict[str, Gripper]
    camera: RGBDCamera
    home: dict[str, np.ndarray] = field(default_factory=dict)  # joint postures at the start
    bellows: list[BellowVisuals] = field(default_factory=list)
    planning: object = None  # planners.planning_scene.PlanningScene, built on first use
    towel: Towel | None = None
    towel_grasp: LayerPinch | None = None  # the towel pinch, part of the simulated physics
    towel_rest: TowelRest | None = None
    props: dict[str, Prop] = field(default_factory=dict)   # by name: planned, watched for explosions

    def add_prop(self, name: str, spec: PropSpec, pose: Pose | tuple, planned: bool = True) -> Prop:
        """Build a prop from its spec with its frame at `pose` (a Pose or a position)
        and register it: the planner avoids it from the next motion on (or ignores it
        with `planned=False`, as it does the towel: small loose bits), motions name it
        in `may_touch`, and the health check watches it. Use `on_table` for a pose
        standing on the table."""
        self._check_name(name)
        pose = pose if isinstance(pose, Pose) else Pose(tuple(pose))
        return self.adopt_prop(name, spec.build(self.world.cid, pose), spec, planned)

    def adopt_prop(self, name: str, body: int, spec: PropSpec | None = None, planned: bool = True) -> Prop:
        """Register a body built some other way (raw PyBullet) as a named prop. The
        planner copies its base link's shapes (boxes, spheres, cylinders, capsules, meshes)."""
        self._check_name(name)
        prop = Prop(name, body, spec, self.world.cid, planned)
        self.props[name] = prop
        return prop

    def _check_name(self, name: str) -> None:
        if name in self.props or name in ("floor", "table", "torso"):
            raise ValueError(f"a prop called '{name}' is already in the scene")

    def on_table(self, spec: PropSpec, x: float, y: float, yaw_deg: float = 0.0) -> Pose:
        """The pose that stands `spec` upright on the table top at (x, y), turned by `yaw_deg`."""
        return Pose((x, y, self.table_top_z + spec.rest_height_m), rpy_to_quat(0.0, 0.0, np.radians(yaw_deg)))

    def watch(self) -> None:
        """Someone is watching (GUI, video): draw the visual-only parts from now on."""
        if self.config.show_bellows and not self.bellows:
            self.bellows = [BellowVisuals(g) for g in self.grippers.values()]

    def prepare_render(self) -> None:
        """Bring visual-only parts (bellows) up to date before a frame is drawn."""
        for visuals in self.bellows:
            visuals.update()

    @property
    def table_top_z(self) -> float:
        return self.config.table.height_m

    def static_bodies(self) -> list[int]:
        return [self.floor, self.table, self.torso]


def _box_body(cid: int, boxes: list[tuple[tuple, tuple]], rgba, friction: float = 0.6) -> int:
    """A static body made of boxes given as (half_extents, centre)."""
    halves = [list(h) for h, _ in boxes]
    centres = [list(c) for _, c in boxes]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves,
                                      collisionFramePositions=centres, physicsClientId=cid)
    vis = p.createVisualShapeArray([p.GEOM_BOX] * len(boxes), halfExtents=halves,
                                   visualFramePositions=centres, rgbaColors=[list(rgba)] * len(boxes),
                                   physicsClientId=cid)
    body = p.createMultiBody(0, col, vis, [0, 0, 0], physicsClientId=cid)
    p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=cid)
    return body


def _build_table(cid: int, t: TableConfig) -> int:
    cx, cy = t.centre_xy
    hx, hy = t.size_xy[0] / 2, t.size_xy[1] / 2
    top = ((hx, hy, t.thickness_m / 2), (cx, cy, t.height_m - t.thickness_m / 2))
    leg_h = (t.height_m - t.thickness_m) / 2
    legs = [((0.025, 0.025, leg_h), (cx + sx * (hx - 0.05), cy + sy * (hy - 0.05), leg_h))
            for sx in (-1, 1) for sy in (-1, 1)]
    return _box_body(cid, [top] + legs, t.rgba, t.friction)


def _build_torso(cid: int, c: SceneConfig) -> int:
    x0, x1 = c.torso_x_range
    body = ((abs(x1 - x0) / 2, c.torso_half_width_m, c.shoulder_height_m / 2),
            ((x0 + x1) / 2, 0.0, c.shoulder_height_m / 2))
    head_x = x0 + 0.08
    neck_top = c.camera.position[2] - 0.05
    neck = ((0.03, 0.03, (neck_top - c.shoulder_height_m) / 2),
            (head_x, 0.0, (neck_top + c.shoulder_height_m) / 2))
    return _box_body(cid, [body, neck], (0.62, 0.64, 0.68, 1.0))


def build_scene(world: World, config: SceneConfig = SceneConfig(),
                rng: np.random.Generator | None = None) -> Scene:
    """`rng` seeds every sensor in the scene (camera depth noise, pressure sensors)."""
    cid = world.cid
    rng = rng if rng is not None else np.random.default_rng(0)
    camera_rng, board_rng, watch_rng = rng.spawn(3)   # spawn(3) keeps spawn(2)'s first two
    floor = _box_body(cid, [((3.0, 3.0, 0.01), (0.0, 0.0, -0.01))], (0.85, 0.85, 0.85, 1.0))
    table = _build_table(cid, config.table)
    torso = _build_torso(cid, config)
    arms: dict[str, Arm] = {}
    grippers: dict[str, Gripper] = {}
    home: dict[str, np.ndarray] = {}
    body_urdf = None
    if config.gripper is not None:
        body_urdf = arm_with_gripper_urdf(config.arm_spec.urdf, config.arm_spec.flange_link, config.gripper)
    for mount in config.arms:
        base = Pose(mount.base_position, rpy_to_quat(0.0, 0.0, mount.base_yaw_rad))
        tcp = config.gripper.geometry.tcp_offset_m if config.gripper is not None else 0.0
        arm = Arm(world, mount.name, base, config.arm_spec, body_urdf, tcp)
        q_home = arm.kinematics.inverse(Pose(mount.home_flange_position, FLANGE_DOWN),
                                        config.arm_spec.rest_posture)
        if q_home is None:
            raise ValueError(f"arm '{mount.name}': home flange position {mount.home_flange_position} is unreachable")
        arm.reset(q_home)
        arms[mount.name] = arm
        home[mount.name] = q_home
    if config.gripper is not None:
        system = GripperSystem(world, {name: arm.body for name, arm in arms.items()}, config.gripper, board_rng)
        grippers = system.grippers
    camera = RGBDCamera(cid, config.camera, camera_rng, watch_rng)
    scene = Scene(world, config, floor, table, torso, arms, grippers, camera, home)
    camera.before_capture.append(scene.prepare_render)
    if world.config.gui:
        scene.watch()
    if config.towel is not None:
        scene.towel = Towel(cid, config.towel, config.table.height_m)
        if grippers:
            scene.towel_grasp = LayerPinch(scene.towel, grippers, table, config.pinch_rule)
            world.add_period_hook(scene.towel_grasp.update)
        if config.towel_rest is not None:
            scene.towel_rest = TowelRest(scene.towel, scene.static_bodies(), config.towel_rest)
            world.add_period_hook(scene.towel_rest.update)
        world.run_for(config.towel.settle_s)
        # Ground truth for perception: the edge midpoints where the towel came to rest.
        scene.towel.initial_edge_midpoints = scene.towel.edge_midpoints()
    return scene
