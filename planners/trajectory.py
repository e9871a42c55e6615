"""Jerk-limited, time-optimal joint trajectories through waypoints, timed by ruckig.

ruckig 0.19 (free edition) plans one segment at a time (intermediate waypoints are a
Pro feature), so a path is timed segment by segment, each from rest to rest with
Phase synchronisation: every joint then moves in proportion along the straight
joint-space edge, which keeps the motion on the edge a planner has checked.
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
import ruckig

from app.profiling import timed


@dataclass(frozen=True)
class JointLimits:
    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]

    def scaled(self, factor: float) -> "JointLimits":
        """Velocity scaled by `factor`, acceleration by factor^2, jerk by factor^3:
        the same motion profile played slower."""
        return JointLimits(tuple(v * factor for v in self.velocity),
                           tuple(a * factor**2 for a in self.acceleration),
                           tuple(j * factor**3 for j in self.jerk))


class TrajectoryError(RuntimeError):
    pass


class JointTrajectory:
    """Piecewise ruckig segments; `sample(t)` gives (position, velocity, acceleration)."""

    def __init__(self, segments: list[ruckig.Trajectory], waypoints: np.ndarray):
        self._segments = segments
        self._starts = [0.0]
        for s in segments[:-1]:
            self._starts.append(self._starts[-1] + s.duration)
        self.waypoints = waypoints
        self.duration = float(sum(s.duration for s in segments))

    def sample(self, t: float):
        if not self._segments:
            q = self.waypoints[-1]
            return q.copy(), np.zeros_like(q), np.zeros_like(q)
        t = min(max(t, 0.0), self.duration)
        i = bisect.bisect_right(self._starts, t) - 1
        pos, vel, acc = self._segments[i].at_time(t - self._starts[i])
        return np.array(pos), np.array(vel), np.array(acc)


@timed("planning")
def time_parametrise(waypoints, limits: JointLimits) -> JointTrajectory:
    """Time a joint-space polyline (N x dof) rest-to-rest at every waypoint."""
    waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
    dof = waypoints.shape[1]
    otg = ruckig.Ruckig(dof)
    inp = ruckig.InputParameter(dof)  # reused: building one costs more than the solve
    inp.current_velocity = inp.current_acceleration = [0.0] * dof
    inp.target_velocity = inp.target_acceleration = [0.0] * dof
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = limits.velocity, limits.acceleration, limits.jerk
    inp.synchronization = ruckig.Synchronization.Phase
    segments = []
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        if float(np.max(np.abs(b - a))) < 1e-9:
            continue
        inp.current_position, inp.target_position = a.tolist(), b.tolist()
        traj = ruckig.Trajectory(dof)
        result = otg.calculate(inp, traj)
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise TrajectoryError(f"ruckig could not time a segment: {result}")
        segments.append(traj)
    return JointTrajectory(segments, waypoints)


class PathTrajectory:
    """A dense joint path played along its own length s (path-velocity decomposition):
    one ruckig profile for s(t), joint positions interpolated between waypoints. For
    Cartesian moves, whose waypoints are a few millimetres apart: timing each of them
    rest to rest would stop the arm at every one."""

    def __init__(self, waypoints: np.ndarray, profile: ruckig.Trajectory | None, lengths: list[float]):
        self.waypoints = waypoints
        self._profile = profile
        self._s = lengths
        self.duration = float(profile.duration) if profile is not None else 0.0

    def sample(self, t: float):
        q_end = self.waypoints[-1]
        if self._profile is None:
            return q_end.copy(), np.zeros_like(q_end), np.zeros_like(q_end)
        (s,), (ds,), (dds,) = self._profile.at_time(min(max(t, 0.0), self.duration))
        i = min(max(bisect.bisect_right(self._s, s) - 1, 0), len(self._s) - 2)
        span = self._s[i + 1] - self._s[i]
        direction = (self.waypoints[i + 1] - self.waypoints[i]) / span
        q = self.waypoints[i] + direction * (s - self._s[i])
        return q, direction * ds, direction * dds


@timed("planning")
def time_parametrise_path(waypoints, limits: JointLimits) -> PathTrajectory:
    """Time a dense joint path (N x dof) as one rest-to-rest motion along it. The
    path speed limits are the tightest over the path: v_s = min v_j / |dq_j/ds|, and
    likewise for acceleration and jerk (the curvature term is neglected, which is
    fine for paths sampled every few millimetres)."""
    waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
    steps = np.diff(waypoints, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    keep = np.concatenate([[True], lengths > 1e-12])
    waypoints, steps = waypoints[keep], steps[lengths > 1e-12]
    lengths = lengths[lengths > 1e-12]
    if len(lengths) == 0:
        return PathTrajectory(waypoints, None, [0.0])
    s = [0.0] + list(np.cumsum(lengths))
    slope = np.max(np.abs(steps / lengths[:, None]), axis=0)  # worst |dq_j/ds| per joint
    slope = np.maximum(slope, 1e-9)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [float(s[-1])]
    inp.current_velocity = inp.current_acceleration = inp.target_velocity = inp.target_acceleration = [0.0]
    inp.max_velocity = [float(np.min(np.array(limits.velocity) / slope))]
    inp.max_acceleration = [float(np.min(np.array(limits.acceleration) / slope))]
    inp.max_jerk = [float(np.min(np.array(limits.jerk) / slope))]
    profile = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, profile)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise TrajectoryError(f"ruckig could not time the path: {result}")
    return PathTrajectory(waypoints, profile, s)
