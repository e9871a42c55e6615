"""The fast planning checker: never more permissive than the exact world, and plans made with it stay clear."""
import numpy as np
import pybullet as p
import pytest

from app.arm.arm import ARM_LOAD_FLAGS
from app.trials.seeding import seed_everything
from planners.ompl_planner import PlannerSettings, plan_joint_path
from planners.pair_filter import never_close_pairs
from test_planning import crossing_goal, wall_clearance


@pytest.mark.parametrize("robots", [["left"], ["left", "right"]])
def test_fast_is_never_more_permissive_than_exact(wall_scene, robots):
    scene, ps = wall_scene
    rng = np.random.default_rng(3)
    exact, fast = [], []
    for _ in range(1500):
        configuration = {r: scene.home[r] + rng.uniform(-1.2, 1.2, 6) for r in robots}
        exact.append(ps.world.is_valid(configuration))
        fast.append(ps.fast.is_valid(configuration))
    exact, fast = np.array(exact), np.array(fast)
    assert 0.2 < exact.mean() < 0.8                 # the sample has both kinds
    assert not np.any(fast & ~exact)                 # fast never clears what exact rejects
    assert np.mean(exact & ~fast) < 0.05             # and is cautious on few configurations
    for r in robots:
        ps.set_joints(r, scene.home[r])


def test_fast_sees_a_prop_added_later_and_its_moves(wall_scene):
    scene, ps = wall_scene
    q = scene.arms["left"].solve_ik(scene.arms["left"].flange_pose(), scene.home["left"])
    assert ps.fast.is_valid({"left": q})
    wall = ps.world.obstacles["wall"]
    pos, orn = p.getBasePositionAndOrientation(wall, physicsClientId=ps.world.cid)
    flange = scene.arms["left"].flange_pose().position
    ps.fast.move_obstacle("wall", flange, orn)       # the wall through the left flange
    assert not ps.fast.is_valid({"left": q})
    ps.fast.move_obstacle("wall", pos, orn)
    assert ps.fast.is_valid({"left": q})


def test_a_plan_searched_with_the_fast_checker_clears_the_wall_in_the_exact_world(wall_scene):
    scene, ps = wall_scene
    arm = scene.arms["left"]
    seed_everything(0)
    checks = ps.fast.checks
    result = plan_joint_path(ps.world, ["left"], scene.home["left"], crossing_goal(scene), arm.lower, arm.upper,
                             PlannerSettings(try_direct=False, time_budget_s=3.0), checker=ps.fast)
    assert result.ok and len(result.path) > 2
    assert ps.fast.checks - checks > 50              # the search used it
    assert wall_clearance(ps, result.path) > 0.0


def test_an_attached_object_sends_planning_back_to_the_exact_world(wall_scene):
    scene, ps = wall_scene
    assert ps.fast.usable
    ps.world.attach("wall", "wall", "left", scene.arms["left"].flange_link)
    assert not ps.fast.usable
    ps.world.detach("wall")
    assert ps.fast.usable


def test_never_close_pairs_keep_pairs_that_collide(wall_scene):
    scene, ps = wall_scene
    urdf = scene.arms["left"].body_urdf
    pairs = set(never_close_pairs(urdf, ARM_LOAD_FLAGS))
    assert pairs == set(never_close_pairs(urdf, ARM_LOAD_FLAGS))  # cached, same answer
    robot = ps.world.robots["left"]
    rng = np.random.default_rng(4)
    touched = set()
    for _ in range(400):
        if not ps.world.is_valid({"left": scene.home["left"] + rng.uniform(-1.5, 1.5, 6)}):
            touched |= {(min(h[1], h[3]), max(h[1], h[3])) for h in ps.world.last_hits
                        if h[0] == h[2] == robot.body}
    assert touched and not (touched & pairs)
    ps.set_joints("left", scene.home["left"])


def test_lever_arms_bound_how_far_any_collision_vertex_moves(wall_scene):
    import pinocchio as pin
    from planners.motion_bound import _vertices
    scene, ps = wall_scene
    fast = ps.fast
    levers = fast.lever_arms("left")
    assert np.all(levers < 1.0) and levers[0] > 0.8 and levers[-1] < 0.25  # shoulder ~0.96 m, wrist roll ~0.17 m
    model, data, geometry, gdata = fast.model, fast.model.createData(), fast.geometry, pin.GeometryData(fast.geometry)
    left = [i for i, r in enumerate(fast._robot_of) if r == "left"]
    index = [fast._q_index["left"][j] for j in ps.world.robots["left"].joints]

    def vertices(q):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        return np.vstack([(gdata.oMg[i].rotation @ _vertices(geometry.geometryObjects[i].geometry).T).T
                          + gdata.oMg[i].translation for i in left])

    rng = np.random.default_rng(5)
    ratios = []
    for _ in range(300):
        q = pin.randomConfiguration(model)
        dq = rng.uniform(-0.05, 0.05, 6)
        q2 = q.copy()
        q2[index] += dq
        moved = np.linalg.norm(vertices(q2) - vertices(q), axis=1).max()
        bound = float(np.sum(levers * np.abs(dq)))
        assert moved <= bound + 1e-9
        ratios.append(moved / bound)
    assert max(ratios) > 0.6  # a bound, not a wild over-estimate
