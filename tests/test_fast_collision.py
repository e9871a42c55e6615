"""The fast planning checker: never more permissive than the exact world, and plans made with it stay clear."""
import numpy as np
import pybullet as p
import pytest

from app.arm.arm import ARM_LOAD_FLAGS
from app.trials.seeding import seed_everything
from planners.ompl_planner import PlannerSettings, edge_valid, plan_joint_path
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
    from planners.motion_bound import vertices as shape_points
    scene, ps = wall_scene
    fast = ps.fast
    levers = fast.lever_arms("left")
    assert np.all(levers < 1.0) and levers[0] > 0.8 and levers[-1] < 0.25  # shoulder ~0.96 m, wrist roll ~0.17 m
    model, data, geometry, gdata = fast.model, fast.model.createData(), fast.geometry, pin.GeometryData(fast.geometry)
    left = [i for i, r in enumerate(fast._robot_of) if r == "left"]
    index = [fast._q_index["left"][j] for j in ps.world.robots["left"].joints]

    def world_points(q):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        return np.vstack([(gdata.oMg[i].rotation @ shape_points(geometry.geometryObjects[i].geometry).T).T
                          + gdata.oMg[i].translation for i in left])

    rng = np.random.default_rng(5)
    ratios = []
    for _ in range(300):
        q = pin.randomConfiguration(model)
        dq = rng.uniform(-0.05, 0.05, 6)
        q2 = q.copy()
        q2[index] += dq
        moved = np.linalg.norm(world_points(q2) - world_points(q), axis=1).max()
        bound = float(np.sum(levers * np.abs(dq)))
        assert moved <= bound + 1e-9
        ratios.append(moved / bound)
    assert max(ratios) > 0.6  # a bound, not a wild over-estimate


def _closest(ps, robot, q):
    """Closest-point distance from `robot` at q to the wall, the table and the right arm:
    independent of both checkers."""
    ps.world.set_joints(robot, q)
    others = [ps.world.obstacles["wall"], ps.world.obstacles["table"], ps.world.robots["right"].body]
    body = ps.world.robots[robot].body
    return min(min((c[8] for c in p.getClosestPoints(body, o, 0.2, physicsClientId=ps.world.cid)), default=0.2)
               for o in others)


def test_a_certified_step_keeps_the_arm_clear_all_the_way(wall_scene):
    """safe_step's promise, checked by closest points at 40 points along each certified step."""
    scene, ps = wall_scene
    rng = np.random.default_rng(5)
    ps.fast.copy_still_robots(["left"])
    tested = 0
    for _ in range(300):
        q = scene.home["left"] + rng.uniform(-1.0, 1.0, 6)
        dq = rng.uniform(-1.0, 1.0, 6)
        if not ps.world.is_valid({"left": q}):
            continue
        s = ps.fast.safe_step(["left"], q, dq, clear_m=0.002, wanted=1.0)
        if not 0 < s < np.inf:
            continue
        tested += 1
        along = [q + dq * s * u for u in np.linspace(0, 1, 40)]
        assert min(_closest(ps, "left", x) for x in along) >= 0.002 - 2e-4, (q, dq, s)
        assert all(ps.world.is_valid({"left": x}, margin_m=0.0) for x in along)    # itself too
    assert tested > 100
    a, b = scene.home["left"], crossing_goal(scene)             # towards the wall: steps the wall limits
    for t in np.linspace(0, 0.6, 13):
        q = a + (b - a) * t
        if ps.world.is_valid({"left": q}):
            s = ps.fast.safe_step(["left"], q, b - a, clear_m=0.002, wanted=1.0 - t)
            assert min(_closest(ps, "left", q + (b - a) * s * u) for u in np.linspace(0, 1, 40)) >= 0.002 - 2e-4
    body, self_hits = ps.world.robots["left"].body, 0                # moves that end in the arm itself
    while self_hits < 15:
        q, dq = scene.home["left"] + rng.uniform(-2.5, 2.5, 6), rng.uniform(-1.5, 1.5, 6)
        path = [q + dq * u for u in np.linspace(0, 1, 60)]
        valid = [ps.world.is_valid({"left": x}, margin_m=0.0) for x in path]
        if not valid[0] or all(valid):
            continue
        first = valid.index(False)
        ps.world.is_valid({"left": path[first]}, margin_m=0.0)
        if not all(h[0] == h[2] == body for h in ps.world.last_hits):
            continue
        self_hits += 1
        t = 0.0               # walk by certified steps: the walk must stall before the arm meets itself
        for _ in range(2000):
            step = ps.fast.safe_step(["left"], q + dq * t, dq, clear_m=0.002, wanted=1.0 - t)
            if step < 1e-6:
                break
            t += step
            assert t < first / 59
    ps.set_joints("left", scene.home["left"])


def test_certified_steps_still_see_the_wall_and_save_exact_checks(wall_scene):
    scene, ps = wall_scene
    arm = scene.arms["left"]
    levers = ps.fast.lever_arms("left")
    ps.fast.copy_still_robots(["left"])
    blocked = (scene.home["left"], crossing_goal(scene))          # the straight move sweeps through the wall
    assert not edge_valid(ps.world, ["left"], *blocked, 0.002, levers=levers, bounds=ps.fast)
    free = (scene.home["left"], scene.home["left"] + np.array([0.6, -0.3, 0.0, 0.5, 0.4, 1.0]))
    counts = {}
    for bounds in (None, ps.fast):
        before = ps.world.checks
        assert edge_valid(ps.world, ["left"], *free, 0.002, levers=levers, bounds=bounds)
        counts[bounds is None] = ps.world.checks - before
    assert counts[False] * 5 < counts[True]                       # far fewer exact samples
    seed_everything(0)
    result = plan_joint_path(ps.world, ["left"], scene.home["left"], crossing_goal(scene), arm.lower, arm.upper,
                             PlannerSettings(try_direct=False, time_budget_s=3.0), checker=ps.fast)
    assert result.ok and wall_clearance(ps, result.path) > 0.0
    ps.set_joints("left", scene.home["left"])


def test_the_cheap_and_the_coal_bounds_never_exceed_the_exact_distance(wall_scene):
    """Per pair: sphere (or box) bound <= coal bound <= PyBullet's closest-point distance."""
    scene, ps = wall_scene
    rng = np.random.default_rng(8)
    cid, seen = ps.world.cid, 0
    ps.fast.copy_still_robots(["left"])
    for _ in range(25):
        q = scene.home["left"] + rng.uniform(-1.2, 1.2, 6)
        ps.world.set_joints("left", q)
        links, cheap, fine = ps.fast.pair_gaps(["left"], q)
        assert np.all(cheap <= np.maximum(fine, 0.0) + 1e-6)     # (overlapping: both only say so)
        nearest = {}          # PyBullet answers per link pair (a compound obstacle is one body)
        for key, bound in zip(links, fine):
            nearest[key] = min(bound, nearest.get(key, np.inf))
        for (a, la, b, lb), bound in nearest.items():
            if bound > 0.05:
                continue                 # only near pairs: each query costs ~0.1 ms
            exact = p.getClosestPoints(a, b, 0.2, la, lb, physicsClientId=cid)
            assert bound <= min(c[8] for c in exact) + 2e-4
            seen += 1
    assert seen > 100
    ps.set_joints("left", scene.home["left"])


def test_the_lazy_step_equals_the_step_from_every_pairs_coal_distance(wall_scene):
    """Refining only the pairs that could limit the step loses nothing against refining all."""
    scene, ps = wall_scene
    rng = np.random.default_rng(9)
    ps.fast.copy_still_robots(["left"])
    live = ps.fast._pair_mask(frozenset(["left"]), frozenset())
    compared = 0
    for _ in range(60):
        q, dq = scene.home["left"] + rng.uniform(-1.2, 1.2, 6), rng.uniform(-1.0, 1.0, 6)
        closing = ps.fast._weights(("left",)) @ np.abs(dq)
        _, _, fine = ps.fast.pair_gaps(["left"], q)
        use = live & (closing > 0)
        if np.any(fine[use] < 0.002):
            continue
        every = min(1.0, float(np.min((fine[use] - 0.002) / closing[use])))
        lazy = ps.fast.safe_step(["left"], q, dq, clear_m=0.002, wanted=1.0)
        assert lazy == pytest.approx(every, rel=1e-5)    # (GJK's answers vary in the 7th digit)
        compared += 1
    assert compared > 20
    ps.set_joints("left", scene.home["left"])
