"""Perception and waiting behaviours."""
from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from app.perception.towel_detection import detect_towel, write_images


class DetectTowel(py_trees.behaviour.Behaviour):
    """Captures a head-camera frame and finds the towel's grasp points (paper §III-C).
    Writes the detection to the blackboard key `key`; FAILURE if no towel is seen.
    With `debug_dir`, writes each pipeline step's image there."""

    def __init__(self, name: str, scene, key: str = "towel_detection", debug_dir: str | None = None):
        super().__init__(name)
        self.scene, self.key, self.debug_dir = scene, key, debug_dir
        self.board = self.attach_blackboard_client(name)
        self.board.register_key(key, access=Access.WRITE)

    def update(self) -> Status:
        detection = detect_towel(self.scene.camera.capture(), keep_images=self.debug_dir is not None)
        if detection is None:
            self.feedback_message = "no towel in the camera image"
            return Status.FAILURE
        if self.debug_dir:
            write_images(detection, self.debug_dir)
        self.board.set(self.key, detection)
        return Status.SUCCESS


class WaitSim(py_trees.behaviour.Behaviour):
    """Succeeds after `seconds` of simulated time (py_trees' Timer counts wall time)."""

    def __init__(self, name: str, world, seconds: float):
        super().__init__(name)
        self.world, self.seconds, self._t0 = world, seconds, 0.0

    def initialise(self) -> None:
        self._t0 = self.world.sim_time

    def update(self) -> Status:
        return Status.SUCCESS if self.world.sim_time - self._t0 >= self.seconds else Status.RUNNING
