"""The layer pinch (app/gripper/layer_pinch.py) on a bench rig: grippers on fixed
stands, pointing down, and a towel hanging in a vertical plane, clipped by its top
row to the world until the clip is let go. Each test is a physical claim."""
import numpy as np
import pybullet as p
import pytest

from app.experiments.common import STAND_POSE
from app.gripper.layer_pinch import LayerPinch, PinchRule
from app.gripper.modes import AbAd, Open
from app.gripper.stand import mount_on_stands
from app.sim.towel import Towel, TowelConfig
from app.sim.world import World
from app.spatial import Pose

OPEN = AbAd(root_flexion_deg=5, tip_deg=-5)     # distal pads parallel, ~34 mm apart
CLOSE = AbAd(root_flexion_deg=60, tip_deg=-5)   # pads meet near the tips


class Rig:
    def __init__(self, stands_y=(0.0,), towel_offset_y=0.0, towel_mass_kg=TowelConfig().mass_kg, rule=PinchRule()):
        self.world = World()
        cid = self.world.cid
        poses = {f"g{i}": Pose((0.0, y, STAND_POSE.position[2]), STAND_POSE.orientation)
                 for i, y in enumerate(stands_y)}
        self.grippers = mount_on_stands(self.world, poses, rng=np.random.default_rng(0))
        self.command(OPEN)
        self.world.run_for(0.8)
        faces = next(iter(self.grippers.values())).distal_pad_faces()
        mid = (faces["a"].centre + faces["b"].centre) / 2
        scale = towel_mass_kg / TowelConfig().mass_kg  # stiffer in proportion: it stretches as the default does
        config = TowelConfig(pitch_rad=np.pi / 2, centre_xy=(mid[0], towel_offset_y), drop_height_m=0.0,
                             mass_kg=towel_mass_kg, spring_stiffness=TowelConfig().spring_stiffness * scale,
                             spring_damping=TowelConfig().spring_damping * scale)
        self.towel = Towel(cid, config, mid[2] + 0.03 - config.size_m / 2)  # top edge 3 cm above the pads
        nodes = self.towel.node_positions()
        top = np.where(nodes[:, 2] > nodes[:, 2].max() - 1e-4)[0]
        self.clips = [p.createSoftBodyAnchor(self.towel.body, int(i), -1, -1, physicsClientId=cid) for i in top]
        self.top_z = float(nodes[:, 2].max())
        floor = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[1, 1, 0.01], physicsClientId=cid),
                                  -1, [0, 0, -0.5], physicsClientId=cid)
        self.pinch = LayerPinch(self.towel, self.grippers, floor, rule)
        self.world.add_period_hook(self.pinch.update)
        self.world.run_for(0.3)

    def command(self, command, names=None):
        for name in names or self.grippers:
            self.grippers[name].command(command)

    def unclip(self):
        for clip in self.clips:
            p.removeConstraint(clip, physicsClientId=self.world.cid)

    def pinch_and_unclip(self, names=None):
        """Close on the hanging towel, let the clip go, let it hang from the pads."""
        self.command(CLOSE, names)
        self.world.run_for(1.0)
        self.unclip()
        self.world.run_for(0.5)

    def hang_load(self, kg: float) -> int:
        """A weight (no collisions) hung from the towel's two lowest nodes."""
        cid = self.world.cid
        nodes = self.towel.node_positions()
        bottom = np.argsort(nodes[:, 2])[:2]
        load = p.createMultiBody(kg, p.createCollisionShape(p.GEOM_SPHERE, radius=0.01, physicsClientId=cid), -1,
                                 nodes[bottom].mean(axis=0).tolist(), physicsClientId=cid)
        p.setCollisionFilterGroupMask(load, -1, 0, 0, physicsClientId=cid)
        p.changeDynamics(load, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
        for i in bottom:
            p.createSoftBodyAnchor(self.towel.body, int(i), load, -1, physicsClientId=cid)
        return load

    def slip_load_n(self, step_kg=0.02, dwell_s=0.3, slide_m=0.003):
        """Raise a hanging weight step by step until the held towel slides more than
        `slide_m` along the pads in one step: (the total hanging weight then, N; the
        friction limit the pinch reported just before that step)."""
        load, kg = self.hang_load(0.02), 0.02
        self.world.run_for(dwell_s)
        while kg < 3.0:
            pinch = self.pinch.pinches["g0"]
            if pinch is None:
                break
            limit, slipped = self.pinch.friction_limit_n("g0"), pinch.slipped_m
            kg += step_kg
            p.changeDynamics(load, -1, mass=kg, physicsClientId=self.world.cid)
            self.world.run_for(dwell_s)
            if self.pinch.pinches["g0"] is None or pinch.slipped_m - slipped > slide_m:
                break
        return (kg + self.towel.config.mass_kg) * 9.81, limit

    def patch_points(self, name="g0") -> np.ndarray:
        """The pinch's hold points on its patch (the held towel), in pad a's frame."""
        pinch = self.pinch.pinches[name]
        return self.pinch._in_pad_frame(self.grippers[name], pinch.patch, pinch.points)

    def patch_turn_deg(self, before, name="g0") -> float:
        """How far the patch has turned relative to pad a since `patch_points` gave `before` (deg)."""
        here = self.patch_points(name)
        a, b = here - here.mean(axis=0), before - before.mean(axis=0)
        cos = np.clip(np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)), -1, 1)
        return float(np.degrees(np.arccos(cos)).max())

    def hang_corner_load(self, kg: float) -> float:
        """A weight (no collisions) hung from the towel's bottom node farthest to one
        side of the pinch: a twist about the pads' normal of about weight x that
        horizontal distance (N m, returned)."""
        cid = self.world.cid
        nodes = self.towel.node_positions()
        patch = np.asarray(p.getBasePositionAndOrientation(self.pinch.pinches["g0"].patch, physicsClientId=cid)[0])
        bottom = np.where(nodes[:, 2] < nodes[:, 2].min() + 0.01)[0]
        lever = np.linalg.norm((nodes[bottom] - patch)[:, :2], axis=1)
        corner = int(bottom[np.argmax(lever)])
        load = p.createMultiBody(kg, p.createCollisionShape(p.GEOM_SPHERE, radius=0.01, physicsClientId=cid), -1,
                                 nodes[corner].tolist(), physicsClientId=cid)
        p.setCollisionFilterGroupMask(load, -1, 0, 0, physicsClientId=cid)
        p.changeDynamics(load, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
        p.createSoftBodyAnchor(self.towel.body, corner, load, -1, physicsClientId=cid)
        return kg * 9.81 * float(lever.max())

    def top_drop_m(self) -> float:
        return self.top_z - float(self.towel.node_positions()[:, 2].max())

    def close(self):
        self.world.close()


@pytest.fixture
def rig():
    made = []

    def make(**kwargs):
        made.append(Rig(**kwargs))
        return made[-1]
    yield make
    for r in made:
        r.close()


@pytest.mark.parametrize("stall", [0.0, 0.03], ids=["one_ply_rule", "pads_stopped_rule"])
def test_a_towel_layer_between_closing_pads_is_pinched_and_held(rig, stall):
    r = rig(rule=PinchRule(stall_speed_m_s=stall))
    r.command(CLOSE)
    r.world.run_for(1.0)
    pinch = r.pinch.pinches["g0"]
    assert pinch is not None and r.pinch.holding("g0")
    assert r.pinch.rule.min_layer_m <= pinch.thickness_m <= r.pinch.rule.max_layer_m  # the layer keeps the pads apart
    assert r.pinch.friction_limit_n("g0") > 0.06 * 9.81                              # squeeze from the contacts
    r.unclip()
    r.world.run_for(1.5)
    assert r.pinch.holding("g0") and r.top_drop_m() < 0.02


@pytest.mark.parametrize("stall", [0.0, 0.03], ids=["one_ply_rule", "pads_stopped_rule"])
def test_open_fingers_hold_nothing(rig, stall):
    r = rig(rule=PinchRule(stall_speed_m_s=stall))  # open and still: "stopped", but one ply spans no 34 mm
    r.world.run_for(1.0)
    assert r.pinch.pinches["g0"] is None
    r.unclip()
    r.world.run_for(0.6)
    assert r.top_drop_m() > 0.3  # fell: nothing between the pads held it


def test_fingers_closed_beside_the_towel_hold_nothing(rig):
    r = rig(towel_offset_y=0.2)  # the towel hangs 5 cm beside the pads' footprint
    r.command(CLOSE)
    r.world.run_for(1.0)
    assert r.pinch.pinches["g0"] is None


def test_opening_the_fingers_lets_the_towel_go(rig):
    r = rig()
    r.pinch_and_unclip()
    assert r.pinch.holding("g0")
    r.command(Open())
    r.world.run_for(0.6)
    assert r.pinch.pinches["g0"] is None and r.top_drop_m() > 0.1


def test_the_pinch_slips_at_friction_times_squeeze_and_a_weaker_squeeze_slips_sooner(rig):
    strong = rig()
    strong.pinch_and_unclip()
    strong_slip, strong_limit = strong.slip_load_n()
    # measured: slips at 6.3-6.7 N against a 5.3-5.6 N limit (the towel's own soft
    # contact with the pads adds a little friction the limit does not count)
    assert strong_slip == pytest.approx(strong_limit, rel=0.25)
    weak = rig()
    weak.command(AbAd(root_flexion_deg=30, tip_deg=-5))
    weak.world.run_for(1.0)
    weak.unclip()
    weak.world.run_for(0.5)
    weak_slip, weak_limit = weak.slip_load_n()
    assert weak_limit < 0.7 * strong_limit and weak_slip < 0.7 * strong_slip


def test_a_towel_heavier_than_the_friction_limit_slips_through_the_pads(rig):
    r = rig(towel_mass_kg=2.0)  # 19.6 N; the pinch holds about 10 N
    r.command(CLOSE)
    r.world.run_for(1.0)
    assert r.pinch.friction_limit_n("g0") < 2.0 * 9.81
    r.unclip()
    r.world.run_for(2.0)
    assert r.pinch.pinches["g0"] is None and r.top_drop_m() > 0.3


def test_the_pinch_holds_a_twist_below_its_torsional_friction_and_turns_past_it(rig):
    turned = {}
    for kg in (0.01, 0.2):
        r = rig()
        r.pinch_and_unclip()
        limit, before = r.pinch.torsion_limit_nm("g0"), r.patch_points()
        twist = r.hang_corner_load(kg)
        r.world.run_for(1.5)
        assert r.pinch.holding("g0")
        turned[twist / limit] = r.patch_turn_deg(before)
    (light, light_deg), (heavy, heavy_deg) = sorted(turned.items())
    assert light < 0.5 and heavy > 2.0        # the loads' twists, in torsion limits
    assert light_deg < 3.0 and heavy_deg > 20.0


def test_one_gripper_letting_go_leaves_the_other_holding(rig):
    r = rig(stands_y=(-0.08, 0.08))
    r.command(CLOSE)
    r.world.run_for(1.0)
    assert r.pinch.holding("g0") and r.pinch.holding("g1")
    assert not set(r.pinch.held_nodes["g0"]) & set(r.pinch.held_nodes["g1"])
    r.unclip()
    r.world.run_for(0.5)
    # Let go the pinch made first: its release once dropped one of the other's anchors.
    first, other = sorted(("g0", "g1"), key=lambda name: r.pinch.pinches[name].formed_at_s)
    kept = r.pinch.pinches[other]
    assert kept.nodes
    before = nodes_in_patch_frame(r, kept)
    r.command(Open(), [first])
    r.world.run_for(1.0)
    assert r.pinch.pinches[first] is None
    assert r.pinch.holding(other) and r.top_drop_m() < 0.05
    # every node the other anchored is still where its anchor holds it on the patch
    assert np.abs(nodes_in_patch_frame(r, kept) - before).max() < 0.001


def nodes_in_patch_frame(r, pinch) -> np.ndarray:
    cid = r.world.cid
    position, orientation = p.getBasePositionAndOrientation(pinch.patch, physicsClientId=cid)
    inv_pos, inv_orn = p.invertTransform(position, orientation)
    nodes = r.towel.node_positions()[pinch.nodes]
    return np.array([p.multiplyTransforms(inv_pos, inv_orn, x.tolist(), [0, 0, 0, 1])[0] for x in nodes])


# --- how many plies lie between the pads: pure geometry, no simulator --------------

def _facing_pads(gap_m: float):
    """Two parallel pad faces `gap_m` apart, a's normal along +x toward b."""
    from app.gripper.gripper import PadFace
    half = dict(half_width=0.011, half_length=0.02)
    a = PadFace(np.zeros(3), np.eye(3), np.array([1.0, 0, 0]), **half)
    b = PadFace(np.array([gap_m, 0, 0]), np.diag([-1.0, 1, -1]), np.array([-1.0, 0, 0]), **half)
    return a, b


def _sheets(*xs, spacing=0.033, n=6):
    """Flat towel sheets in the planes x = xs, spanning the pads: (nodes, triangles)."""
    g = (np.arange(n) - (n - 1) / 2) * spacing + 0.004  # offset: rays cross faces, not only edges
    nodes, triangles = [], []
    for x in xs:
        base = len(nodes)
        nodes += [(x, y, z) for y in g for z in g]
        for i in range(n - 1):
            for j in range(n - 1):
                k = base + i * n + j
                triangles += [(k, k + n, k + 1), (k + 1, k + n, k + n + 1)]
    return np.array(nodes), np.array(triangles)


FOLD_PLY_M = 0.006  # two 3 mm collision margins: the fold towel's


def test_a_two_ply_stack_that_stopped_the_pads_is_pinched_where_one_ply_would_not_be():
    from app.gripper.layer_pinch import PinchRule
    from app.gripper.pad_layer import layer_between_pads
    rule = PinchRule()                    # one ply: up to 10 mm; two, pads stopped: 16 mm for this towel
    a, b = _facing_pads(0.014)
    two = _sheets(0.004, 0.010)
    assert layer_between_pads(a, b, *two, FOLD_PLY_M, rule) is None          # still closing: not yet at the layer
    stopped = layer_between_pads(a, b, *two, FOLD_PLY_M, rule, stopped=True)
    assert stopped is not None and len(stopped) >= rule.min_rays and set(stopped[:, 2]) == {2}
    assert layer_between_pads(a, b, *_sheets(0.007), FOLD_PLY_M, rule, stopped=True) is None  # one ply spans no 14 mm
    assert layer_between_pads(a, b, *two, FOLD_PLY_M, PinchRule(max_plies=1), stopped=True) is None
    near = _facing_pads(0.008)            # a single ply between pads 8 mm apart is pinched, stopped or not
    assert layer_between_pads(*near, *_sheets(0.004), FOLD_PLY_M, rule) is not None


def test_nothing_between_the_pads_is_no_layer_and_pads_stopped_too_far_apart_pinch_nothing():
    from app.gripper.layer_pinch import PinchRule
    from app.gripper.pad_layer import layer_between_pads
    rule = PinchRule()
    assert layer_between_pads(*_facing_pads(0.008), *_sheets(0.02), FOLD_PLY_M, rule) is None  # the sheet is beyond pad b
    four = _sheets(0.004, 0.010, 0.016, 0.022)
    assert layer_between_pads(*_facing_pads(0.026), *four, FOLD_PLY_M, rule, stopped=True) is None  # counts 2 plies at most
    assert layer_between_pads(*_facing_pads(0.026), *four, FOLD_PLY_M, PinchRule(max_plies=4), stopped=True) is not None


def test_crossings_at_one_depth_are_one_ply_and_crossings_a_layer_apart_are_two():
    from app.gripper.pad_layer import plies_crossed, ray_triangle_crossings
    # A ray through an edge shared by two triangles may cross both at the same depth.
    crossings = np.array([[0.005, 0.005 + 1e-9, np.inf], [0.004, np.inf, 0.010], [np.inf, np.inf, np.inf]])
    assert plies_crossed(crossings, 0.0005).tolist() == [1, 2, 0]
    nodes, triangles = _sheets(0.004, 0.010)
    ray = np.array([[0.0, 0.001, 0.002]])
    hits = ray_triangle_crossings(ray, np.array([1.0, 0, 0]), np.array([0.014]), nodes, triangles)
    assert np.sort(hits[np.isfinite(hits)]) == pytest.approx([0.004, 0.010])
    assert plies_crossed(hits, 0.0005).tolist() == [2]


def test_pads_count_as_stopped_only_while_closing_slowly_or_at_rest_never_opening():
    from types import SimpleNamespace
    from app.gripper.layer_pinch import LayerPinch, PinchRule
    dt = 1 / 60
    state = SimpleNamespace(rule=PinchRule(stall_speed_m_s=0.03), _gap_before={},
                            world=SimpleNamespace(config=SimpleNamespace(control_dt=dt)))
    gaps = [0.020, 0.017, 0.0168, 0.0168, 0.0172]  # closing fast, slowly, at rest, opening slowly
    faces = [dict(zip("ab", _facing_pads(gap))) for gap in gaps]
    stopped = [LayerPinch._pads_stopped(state, "g0", f) for f in faces]
    assert stopped == [False, False, True, True, False]   # first: nothing to compare with yet



def _tight_loop(x_a, x_b, spacing=0.033, n=6):
    """One sheet folded back on itself between the pads: the planes x = x_a and x = x_b,
    joined by one row of cells along their top row, which lies across the pads (z 12 mm)."""
    nodes, triangles = _sheets(x_a, x_b, spacing=spacing, n=n)
    nodes[:, 2] += 0.012 - nodes[:, 2].max()
    top = [i * n + n - 1 for i in range(n)]          # z largest, in each sheet
    for i in range(n - 1):
        k, m = top[i], n * n + top[i]
        triangles = np.vstack([triangles, [(k, m, k + n), (k + n, m, m + n)]])
    return nodes, triangles


def test_every_separate_piece_of_towel_between_the_pads_is_held_and_towel_beyond_them_is_not():
    from types import SimpleNamespace
    from app.gripper.layer_pinch import LayerPinch, PinchRule
    from app.gripper.pad_layer import layer_between_pads, pieces_between_pads
    rule = PinchRule()
    a, b = _facing_pads(0.014)
    hold = SimpleNamespace(rule=rule)
    centre = np.array([0.007, 0.0, 0.0])
    # Two plies between the pads (a folded flap's) and a sheet beyond pad b, 4 mm behind it.
    nodes, triangles = _sheets(0.004, 0.010, 0.018)
    sheet = np.arange(len(nodes)) // (len(nodes) // 3)
    rows = layer_between_pads(a, b, nodes, triangles, FOLD_PLY_M, rule, stopped=True)[:, :2]
    pieces = pieces_between_pads(a, b, rows, nodes, triangles)
    assert sorted(set(sheet[piece]) for piece in pieces) == [{0}, {1}]
    held = LayerPinch._nodes_to_hold(hold, pieces, nodes, triangles, centre, set())
    assert sorted(sheet[held]) == [0, 1]            # one of each ply, not the two nearest of one
    # A ply folded into a loop between the pads is one piece: its two nearest nodes. The
    # same two plies joined only beyond the pads (a flap and its crease) are two.
    loop_nodes, loop_triangles = _tight_loop(0.004, 0.010)
    loop_rows = layer_between_pads(a, b, loop_nodes, loop_triangles, FOLD_PLY_M, rule, stopped=True)[:, :2]
    loop = pieces_between_pads(a, b, loop_rows, loop_nodes, loop_triangles)
    assert len(loop) == 1
    assert len(LayerPinch._nodes_to_hold(hold, loop, loop_nodes, loop_triangles, centre, set())) == rule.max_anchored_nodes
    loop_nodes[:, 2] += 0.06
    assert len(pieces_between_pads(a, b, loop_rows, loop_nodes, loop_triangles)) == 2
    # What another gripper holds is left to it; its neighbours in the mesh may be held instead
    # (a hand-over's receiver), never the sheet beyond pad b.
    taken = set(pieces[0].tolist())
    assert set(sheet[LayerPinch._nodes_to_hold(hold, pieces, nodes, triangles, centre, taken)]) == {1}
