"""The robot's scene: table, torso, two arms with BHG-6 grippers, camera, towel and
props, assembled above the physics ground (app/sim), the arms and the grippers."""
from app.scene.assembly import FLANGE_DOWN, ArmMount, Scene, SceneConfig, TableConfig, build_scene

__all__ = ["FLANGE_DOWN", "ArmMount", "Scene", "SceneConfig", "TableConfig", "build_scene"]
