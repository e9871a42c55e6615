"""Joint-space planning with OMPL 2.0.1 over one arm (6 joints) or both (12).

A query names the robots it moves; everything else in the `CollisionWorld` stays
where it is (the other arm is an obstacle). The path OMPL returns is simplified by a
fixed amount of work (not of time: the same seed gives the same path on a loaded
machine), then re-checked densely with the clearance margin, at samples between
which no point of the robot moves more than `dense_step_rad` x 1 m: joint changes
weighted by each joint's lever arm (planners/motion_bound.py: 0.96 m at the
shoulder down to 0.17 m at the wrist roll for the xArm6 with the BHG-6), or, without
levers, by 1 m each (a bound too: no lever reaches 1 m). At 2 mm no real contact can
hide between samples that keep 2 mm of clearance. (The largest single joint change
is not enough: six joints turning 2 mrad together can move a fingertip several
millimetres.)
With the fast checker the samples can lie farther apart: `FastChecker.safe_step`
proves how far the whole robot stays clear by the margin from a sample (distance
bounds per pair of geometries, shrunk by the lever arms of the joints between
them), and the next exact sample goes there; where that proves less than
BOUND_WORTH fixed steps, the fixed spacing is used for a while.
Known gap: the margin is read from `CollisionWorld.colliding_pairs`, i.e. contact
points, which for box-box pairs miss near contact (nothing within 3 mm at a true
0.9 mm). Paths stay clear (true clearance >= 0.2 mm over 45 test plans, by the exact
`CollisionWorld.clearance`), but the 2 mm margin is not guaranteed there yet. A path that fails is thrown away and planned again within the
remaining time budget, never returned. Expected failures come back as a
`PlanResult` with a status and a one-line reason, never as exceptions.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from planners.collision import CollisionWorld
from app.profiling import timed

ou.setLogLevel(ou.LogLevel.LOG_WARN)

PLANNERS = {"RRTConnect": og.RRTConnect, "PRMstar": og.PRMstar, "RRTstar": og.RRTstar, "BITstar": og.BITstar}


@dataclass
class PlanResult:
    status: str                      # success | start_in_collision | goal_in_collision | no_solution
    path: np.ndarray | None = None   # (N, dof) waypoints, start first
    message: str = ""
    plan_time_s: float = 0.0
    attempts: int = 0

    @property
    def ok(self) -> bool:
        return self.status == "success"


@dataclass(frozen=True)
class PlannerSettings:
    planner: str = "RRTConnect"
    time_budget_s: float = 2.0
    # OMPL's validity checking resolution along edges (the search only: returned paths are
    # re-checked exactly). 0.04 rad, measured on bench planning against 0.02: single arm 13.7 -> 8.9 ms,
    # dual 22.4 -> 15.2 ms, cluttered 55 -> 39 ms with median path length 1.38 -> 1.57 rad, all solved.
    edge_step_rad: float = 0.04
    dense_step_rad: float = 0.002    # the final re-check (see the module docstring)
    simplify_steps: int = 100        # shortcut attempts per simplification pass
    try_direct: bool = True          # a straight edge that checks clear needs no planner
    checker: str = "fast"            # the search's checker when one is given: fast | exact (see plan_joint_path)
    certified_steps: bool = True     # space the exact re-check by the checker's clearance bounds (edge_valid)


# A clearance bound costs about three exact checks (safe_step ~3x CollisionWorld.is_valid on random
# moves, measured); one that proves less than this many fixed steps is not worth asking again soon.
BOUND_WORTH = 8


def split(robots: list[str], q: np.ndarray) -> dict[str, np.ndarray]:
    return {r: q[6 * i:6 * (i + 1)] for i, r in enumerate(robots)}


def edge_valid(world: CollisionWorld, robots, a, b, step_rad, allowed=frozenset(), margin_m=None,
               levers=None, bounds=None) -> bool:
    """Checks every `step_rad` x 1 m of point travel (see the module docstring): `levers`
    (m per rad, one per joint; default 1 m) weight the joint changes, summed over both
    arms when both move, since two arms can close on each other twice as fast.
    With `bounds` (a usable FastChecker) the samples may lie farther apart: from each
    sample the next one is as far as its clearance bounds prove the whole way clear by
    the margin (`FastChecker.safe_step`), never closer than the fixed spacing. Each
    sample is still checked in the exact world."""
    weights = 1.0 if levers is None else np.asarray(levers)
    travel = float(np.sum(weights * np.abs(b - a)))
    if bounds is None or not bounds.usable:
        n = max(1, int(np.ceil(travel / step_rad)))
        return all(world.is_valid(split(robots, a + (b - a) * (k / n)), allowed, margin_m) for k in range(1, n + 1))
    fixed = step_rad / travel if travel > 0 else 1.0
    margin = world.margin_m if margin_m is None else margin_m
    t, skip, backoff = 0.0, 0, 1
    while t < 1.0:
        step = fixed
        if skip:
            skip -= 1
        else:
            proven = bounds.safe_step(robots, a + (b - a) * t, b - a, allowed, clear_m=margin, wanted=1.0 - t)
            step = max(fixed, proven)
            if proven >= BOUND_WORTH * fixed:
                backoff = 1
            else:  # too close for a bound to pay: fixed samples for a while, longer each time
                skip, backoff = backoff, 2 * backoff
        t = min(1.0, t + step)
        if not world.is_valid(split(robots, a + (b - a) * t), allowed, margin_m):
            return False
    return True


def path_valid(world: CollisionWorld, robots, path, step_rad, allowed=frozenset(), margin_m=None,
               levers=None, bounds=None) -> bool:
    return world.is_valid(split(robots, path[0]), allowed, margin_m) and all(
        edge_valid(world, robots, a, b, step_rad, allowed, margin_m, levers, bounds)
        for a, b in zip(path[:-1], path[1:]))


def describe_collision(world: CollisionWorld) -> str:
    """The deepest contact that made the world's last check fail, in words."""
    hits = world.last_hits
    if not hits:
        return "no contact"
    names = {r.body: r.name for r in world.robots.values()} | {b: n for n, b in world.obstacles.items()}
    a, la, b, lb, d = min(hits, key=lambda h: h[4])
    return f"{names.get(a, a)} {world.link_name(a, la)} touches {names.get(b, b)} {world.link_name(b, lb)} " \
           f"({d * 1000:.1f} mm)"


@timed("planning")
def plan_joint_path(world: CollisionWorld, robots: list[str], start, goal, lower, upper,
                    settings: PlannerSettings = PlannerSettings(), allowed=frozenset(), checker=None) -> PlanResult:
    """`checker` (planners/fast_collision.py), when given and `settings.checker` is
    "fast", answers OMPL's validity queries; start, goal, the direct edge and the
    final dense re-check stay with the exact `world`. It is more cautious than the
    exact world, so where it rejects the start or goal the search uses the world.
    Its lever arms space the exact dense checks (module docstring)."""
    t0 = time.perf_counter()
    levers = None if checker is None else np.concatenate([checker.lever_arms(r) for r in robots])
    if checker is not None:
        checker.copy_still_robots(robots)
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    if not world.is_valid(split(robots, start), allowed):
        return PlanResult("start_in_collision", message=f"start in collision: {describe_collision(world)}",
                          plan_time_s=time.perf_counter() - t0)
    if not world.is_valid(split(robots, goal), allowed):
        return PlanResult("goal_in_collision", message=f"goal in collision: {describe_collision(world)}",
                          plan_time_s=time.perf_counter() - t0)
    certifier = checker if checker is not None and settings.certified_steps else None
    if settings.try_direct and edge_valid(world, robots, start, goal, settings.dense_step_rad, allowed,
                                          levers=levers, bounds=certifier):
        return PlanResult("success", np.array([start, goal]), plan_time_s=time.perf_counter() - t0, attempts=0)
    if settings.planner not in PLANNERS:
        raise ValueError(f"unknown planner '{settings.planner}' (available: {', '.join(PLANNERS)})")

    dof = len(start)
    # Full-turn joints span 4 pi; plan within half a turn of where they are and go.
    low = np.maximum(lower, np.minimum(start, goal) - np.pi)
    high = np.minimum(upper, np.maximum(start, goal) + np.pi)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    search = world
    if (checker is not None and settings.checker == "fast" and checker.usable
            and checker.is_valid(split(robots, start), allowed) and checker.is_valid(split(robots, goal), allowed)):
        search = checker
    setup.setStateValidityChecker(
        lambda s: search.is_valid(split(robots, np.array([s[i] for i in range(dof)])), allowed))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(settings.edge_step_rad / space.getMaximumExtent())
    # Any path meets an infinite cost threshold: every planner, the optimising ones
    # too, stops at its first solution; the simplifier then shortens it.
    objective = ob.PathLengthOptimizationObjective(info)
    objective.setCostThreshold(ob.Cost(math.inf))
    setup.setOptimizationObjective(objective)
    start_state, goal_state = space.allocState(), space.allocState()
    for i in range(dof):
        start_state[i], goal_state[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(start_state, goal_state)

    attempts = 0
    while True:
        remaining = settings.time_budget_s - (time.perf_counter() - t0)
        if remaining <= 0.01:
            return PlanResult("no_solution", message=f"no collision-free path found in {settings.time_budget_s:g} s "
                              f"({settings.planner}, {attempts} attempts)", plan_time_s=time.perf_counter() - t0,
                              attempts=attempts)
        attempts += 1
        setup.clear()
        setup.setPlanner(PLANNERS[settings.planner](info))
        setup.solve(remaining)
        if not setup.haveExactSolutionPath():
            continue
        solution = setup.getSolutionPath()
        simplifier = og.PathSimplifier(info)
        steps = settings.simplify_steps
        # Measured on `bench planning`: this order gives shorter paths than OMPL's
        # time-bounded simplifySolution, and faster than simplifyMax.
        simplifier.reduceVertices(solution, steps, steps // 5)
        simplifier.partialShortcutPath(solution, steps, steps // 5)
        simplifier.reduceVertices(solution, steps // 2, steps // 10)
        simplifier.collapseCloseVertices(solution)
        path = np.array([[solution.getState(k)[i] for i in range(dof)] for k in range(solution.getStateCount())])
        if path_valid(world, robots, path, settings.dense_step_rad, allowed, levers=levers, bounds=certifier):
            return PlanResult("success", path, plan_time_s=time.perf_counter() - t0, attempts=attempts)
