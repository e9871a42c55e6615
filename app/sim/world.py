"""The physics world: one PyBullet client, a fixed step, and the simulation clock.

Physics runs at a fixed 480 Hz. The gripper's torque law is explicit (TORQUE_CONTROL,
applied before every step), and a spring on a light link is stable only while
sqrt(K/I)*dt stays below ~0.2. At 240 Hz the fingers would need so much added inertia
(armature, see gripper/params.py) that they lag their own bellows and pressure
tracking stops at 3.9 Hz; at 480 Hz a quarter of that armature suffices and tracking
reaches the paper's 5 Hz (`run.py experiment tracking`). Per-step controllers register
a hook; behaviour trees tick at the slower control rate (see `control_dt`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import pybullet as p
import pybullet_data

from app import profiling


@dataclass(frozen=True)
class WorldConfig:
    physics_dt: float = 1.0 / 480.0
    # Behaviour trees and arm set-points update at 60 Hz: fast enough to track ruckig
    # trajectories with velocity feed-forward, slow enough that the Python tick costs
    # a small fraction of the physics steps between ticks (see `run.py bench sim`).
    control_dt: float = 1.0 / 60.0
    gravity: float = -9.81
    solver_iterations: int = 50
    gui: bool = False

    def __post_init__(self):
        ratio = self.control_dt / self.physics_dt
        if self.physics_dt <= 0 or abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError("control_dt must be a positive whole multiple of physics_dt")

    @property
    def steps_per_control(self) -> int:
        return int(round(self.control_dt / self.physics_dt))


class World:
    """Owns one PyBullet client in a deformable-ready world and advances time.

    Every PyBullet call in the app passes `physicsClientId=world.cid`, so several
    worlds can live in one process (tests do this) without touching each other.
    """

    def __init__(self, config: WorldConfig = WorldConfig()):
        self.config = config
        self.cid = p.connect(p.GUI if config.gui else p.DIRECT)
        if self.cid < 0:
            raise RuntimeError("could not connect to PyBullet (is a GUI available?)")
        # The deformable world costs nothing measurable for rigid-only scenes and lets
        # any scene take a soft-body towel later.
        p.resetSimulation(p.RESET_USE_DEFORMABLE_WORLD, physicsClientId=self.cid)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.cid)
        p.setGravity(0, 0, config.gravity, physicsClientId=self.cid)
        p.setPhysicsEngineParameter(
            fixedTimeStep=config.physics_dt,
            numSubSteps=0,
            numSolverIterations=config.solver_iterations,
            # Same overlap order every run: needed for bit-identical repeat trials.
            deterministicOverlappingPairs=1,
            physicsClientId=self.cid,
        )
        if config.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self.cid)
        self.step_count = 0
        self._step_hooks: list[Callable[[], None]] = []
        self._period_hooks: list[Callable[[], None]] = []
        self._kinematics_cid: int | None = None
        self._closed = False

    @property
    def kinematics_cid(self) -> int:
        """A second, physics-free client for IK and FK, so that solving never moves
        the simulated robot (created on first use, closed with the world)."""
        if self._kinematics_cid is None:
            self._kinematics_cid = p.connect(p.DIRECT)
            p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self._kinematics_cid)
        return self._kinematics_cid

    @property
    def sim_time(self) -> float:
        return self.step_count * self.config.physics_dt

    def add_step_hook(self, hook: Callable[[], None]) -> None:
        """Run `hook()` before every physics step (torque laws, pressure dynamics)."""
        self._step_hooks.append(hook)

    def add_period_hook(self, hook: Callable[[], None]) -> None:
        """Run `hook()` after every control period's physics steps (grasp rules,
        monitors: things that need not run at the physics rate)."""
        self._period_hooks.append(hook)

    def step(self) -> None:
        """Advance one physics step."""
        profiling.enter("physics")
        profiling.enter("robot_models")
        for hook in self._step_hooks:
            hook()
        profiling.leave()
        p.stepSimulation(physicsClientId=self.cid)
        profiling.leave()
        self.step_count += 1

    def step_control_period(self) -> None:
        """Advance the physics steps that make up one control period."""
        cid = self.cid
        hooks = self._step_hooks
        # One section pair per step: the hooks nest inside "physics" (exclusive time).
        enter, leave = profiling.enter, profiling.leave
        enter("physics")
        for _ in range(self.config.steps_per_control):
            enter("robot_models")
            for hook in hooks:
                hook()
            leave()
            p.stepSimulation(physicsClientId=cid)
            self.step_count += 1  # per step: hooks may read the clock
        leave()
        enter("robot_models")
        for hook in self._period_hooks:
            hook()
        leave()

    def run_for(self, seconds: float) -> None:
        """Advance whole control periods covering at least `seconds` of sim time."""
        periods = math.ceil(seconds / self.config.control_dt - 1e-9)
        for _ in range(periods):
            self.step_control_period()

    def close(self) -> None:
        if not self._closed:
            if self._kinematics_cid is not None:
                p.disconnect(physicsClientId=self._kinematics_cid)
            p.disconnect(physicsClientId=self.cid)
            self._closed = True

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
