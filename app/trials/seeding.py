"""One trial seed -> every random source the trial uses.

Separate streams (conditions, task, scene sensors: camera depth, pressure sensors) come from one SeedSequence, so a
change in how often one of them is drawn never shifts the others.
"""
from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np


@dataclass
class SeedStreams:
    conditions: np.random.Generator
    task: np.random.Generator
    sensors: np.random.Generator


def seed_everything(seed: int) -> SeedStreams:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    from ompl import util as ou  # imported here: planning is not needed to seed the rest

    # After the first plan in a process OMPL logs an error on re-seeding, yet it does
    # re-seed the generator that every new planner and sampler draws from (trials
    # create theirs afresh), so the same seed gives the same paths: keep it quiet.
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed + 1)  # OMPL ignores a seed of 0
    ou.setLogLevel(level)
    conditions, task, sensors = np.random.SeedSequence(seed).spawn(3)
    return SeedStreams(np.random.default_rng(conditions), np.random.default_rng(task),
                       np.random.default_rng(sensors))
