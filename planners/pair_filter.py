"""Link pairs of one robot model that never come near each other, found by sampling.

MoveIt's setup assistant builds its "never in collision" list the same way: put the
robot in many random configurations (every movable joint uniform within its limits)
and keep the self-collision pairs that were never close. Here "close" is within
Bullet's contact breaking threshold, 2 cm (left as it is: it is a process-wide
global, and changing it would change the simulation's contacts), ten times the
planning margin, so a pair that only grazes in a sliver of configurations is
still kept. The fast planning checker switches the rest off; the planner's final
dense re-check keeps every pair (planners/ompl_planner.py), so a pair that sampling
wrongly dropped can cost a re-plan, never a colliding path.

The list depends only on the model, so it is cached beside the generated URDFs,
keyed by the URDF text, the load flags and the sampling settings.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pybullet as p

CACHE_DIR = Path(__file__).resolve().parents[1] / "assets" / "generated"


NEAR_M = 0.02  # Bullet's default contact breaking threshold: contacts come up to it


def never_close_pairs(urdf: str, flags: int, samples: int = 10000, near_m: float = NEAR_M,
                      seed: int = 0) -> list[tuple[int, int]]:
    """(link_a, link_b) pairs, link_a < link_b, -1 the base, never within `near_m` (<= NEAR_M)."""
    if near_m > NEAR_M:
        raise ValueError(f"contacts are reported only up to {NEAR_M} m")
    key = hashlib.sha1(f"{Path(urdf).read_text()}|{flags}|{samples}|{near_m}|{seed}".encode()).hexdigest()[:12]
    cache = CACHE_DIR / f"{Path(urdf).stem}_never_close_{key}.json"
    if cache.exists():
        return [tuple(pair) for pair in json.loads(cache.read_text())]
    pairs = _sample(urdf, flags, samples, near_m, seed)
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=CACHE_DIR, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(pairs, f)
    os.replace(tmp, cache)  # parallel workers may sample the same model at once
    return pairs


def _sample(urdf: str, flags: int, samples: int, near_m: float, seed: int) -> list[tuple[int, int]]:
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(urdf, useFixedBase=True, flags=flags, physicsClientId=cid)
        infos = [p.getJointInfo(body, j, physicsClientId=cid) for j in range(p.getNumJoints(body, physicsClientId=cid))]
        movable = [i for i in infos if i[2] != p.JOINT_FIXED]
        joints = [i[0] for i in movable]
        lower = np.array([i[8] if i[8] < i[9] else -np.pi for i in movable])
        upper = np.array([i[9] if i[8] < i[9] else np.pi for i in movable])
        links = [-1] + [i[0] for i in infos]
        seen: set[tuple[int, int]] = set()
        rng = np.random.default_rng(seed)
        for _ in range(samples):
            q = rng.uniform(lower, upper)
            p.resetJointStatesMultiDof(body, joints, [[float(v)] for v in q], physicsClientId=cid)
            p.performCollisionDetection(physicsClientId=cid)
            for c in p.getContactPoints(bodyA=body, bodyB=body, physicsClientId=cid):
                if c[8] < near_m:
                    seen.add((min(c[3], c[4]), max(c[3], c[4])))
        return [(a, b) for i, a in enumerate(links) for b in links[i + 1:] if (a, b) not in seen]
    finally:
        p.disconnect(physicsClientId=cid)
