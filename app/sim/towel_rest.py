"""Sleep for a towel at rest, as physics engines deactivate resting rigid bodies.

A towel lying still on the table with nothing near it has nothing to compute, yet
Bullet's deformable solver spends ~1.5 ms of every 480 Hz step on it (its ~60 table
contacts go through the solver each step; the arms and grippers alone cost 0.1 ms).
So, once per control period:

- an awake towel whose nodes all moved less than `still_m` in each of the last
  `still_periods` periods, with no body but the static scene (floor, table, torso)
  inside its bounding box grown by `wake_margin_m`, is put to sleep: Bullet then
  skips it in the solver. Sleep is a pause: Bullet keeps moving a sleeping soft
  body's nodes at the velocities they had (the resting towel jitters at up to
  ~1 mm/s, measured) and offers no way to zero them, so each period they are put
  back where they fell asleep, and wake with the velocities they slept with;
- a sleeping towel is woken as soon as any other body comes inside that margin,
  before the next period's steps. The margin is what a body covers in one period
  at 6 m/s, far above any arm or gripper speed here; a body that is faster still
  meets a live towel anyway, because Bullet wakes a sleeping soft body that an
  active rigid body touches (measured: a box dropped on the sleeping towel rests
  on it and dents it).

Awake, the towel never sleeps on Bullet's own timer (2 s below 0.1 m/s), which would
put to sleep a towel hanging still in a gripper.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.sim.towel import Towel


@dataclass(frozen=True)
class RestRule:
    still_m: float = 1e-4        # per control period: 6 mm/s at 60 Hz; a settled towel creeps ~0.05 mm/s
    still_periods: int = 15      # 0.25 s at rest before sleeping
    wake_margin_m: float = 0.10


class TowelRest:
    def __init__(self, towel: Towel, static_bodies: list[int], rule: RestRule = RestRule()):
        self.towel, self.rule = towel, rule
        self.ignored = set(static_bodies) | {towel.body}
        self.asleep = False
        self.sleeps = 0
        self._still = 0
        self._last = towel.node_positions()
        self._frozen: np.ndarray | None = None
        self._set(p.ACTIVATION_STATE_DISABLE_SLEEPING)

    def _set(self, state: int) -> None:
        p.changeDynamics(self.towel.body, -1, activationState=state, physicsClientId=self.towel.cid)

    def something_near(self) -> bool:
        cid, m = self.towel.cid, self.rule.wake_margin_m
        lo, hi = p.getAABB(self.towel.body, physicsClientId=cid)
        near = p.getOverlappingObjects(np.subtract(lo, m), np.add(hi, m), physicsClientId=cid) or ()
        return any(body not in self.ignored for body, _ in near)

    def update(self) -> None:
        """Once per control period, after its physics steps."""
        if self.asleep:
            if self.something_near():
                self._set(p.ACTIVATION_STATE_DISABLE_SLEEPING)  # wakes it, and no timer sleeps it again
                self.asleep = False
                self._still = 0
            else:
                p.resetMeshData(self.towel.body, vertices=self._frozen, physicsClientId=self.towel.cid)
            return
        nodes = self.towel.node_positions()
        moved = float(np.abs(nodes - self._last).max())
        self._last = nodes
        self._still = self._still + 1 if moved < self.rule.still_m else 0
        if self._still >= self.rule.still_periods and not self.something_near():
            self._set(p.ACTIVATION_STATE_SLEEP)
            self._frozen = nodes
            self.asleep = True
            self.sleeps += 1
