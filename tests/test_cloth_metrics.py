"""The fold measure on cloths placed by hand: flat, folded on top, folded through."""
import numpy as np
import pytest

from app.sim.cloth_metrics import fold_metrics, mesh_crossings, mirror_error_by_row, mirror_pairs, stationary_drift
from app.sim.towel import grid_triangles

N, SIZE = 10, 0.30


def flat():
    xs = np.linspace(-SIZE / 2, SIZE / 2, N)
    return np.array([[x, y, 0.005] for y in xs for x in xs])


def folded(lift_m):
    """The low-column half laid over the high half, `lift_m` above it."""
    nodes = flat()
    moved, partners = mirror_pairs(N, "columns", "low")
    nodes[moved] = nodes[partners] + np.array([0.0, 0.0, lift_m])
    return nodes


def test_a_flat_cloth_scores_zero_and_covers_its_area():
    m = fold_metrics(flat(), flat(), grid_triangles(N), N)
    assert m.fold_performance == pytest.approx(0.0) and m.footprint_ratio == pytest.approx(1.0)
    assert m.stationary_drift_m == 0.0


def test_a_fold_on_top_scores_near_one_with_half_the_footprint():
    m = fold_metrics(folded(0.006), flat(), grid_triangles(N), N)
    assert m.fold_performance > 0.95 and m.layer_pass_through == 0.0
    # columns 4 and 5 land on each other: 4 of the 9 squares across remain covered
    assert m.layer_separation_m == pytest.approx(0.006) and m.footprint_ratio == pytest.approx(4 / 9, abs=0.02)


def test_halves_sunk_through_each_other_are_caught_by_the_layer_check():
    m = fold_metrics(folded(-0.006), flat(), grid_triangles(N), N)
    assert m.fold_performance > 0.95          # the mirror measure alone would pass it
    assert m.layer_pass_through == 1.0 and m.layer_separation_m < 0


def test_mirror_pairs_pair_each_node_once_across_the_midline():
    moved, partners = mirror_pairs(N, "rows", "high")
    assert len(moved) == N * N // 2 and not set(moved) & set(partners)
    assert np.all(moved // N >= N // 2) and np.all(moved // N + partners // N == N - 1)


@pytest.mark.parametrize("n, expected", [(10, 0.797), (16, 0.869)])
def test_a_grid_creased_on_a_node_line_scores_below_a_perfect_fold(n, expected):
    """The measure's resolution: a fold that is perfect but creased on a line of nodes
    leaves every mirrored pair one cell apart, against n/2 cells on average when flat,
    so it scores about 1 - 2/n: a 10 x 10 towel must crease between node lines to reach
    0.8 (docs/folding.md)."""
    xs = np.linspace(-SIZE / 2, SIZE / 2, n)
    flat_nodes = np.array([[x, y, 0.005] for y in xs for x in xs])
    crease = xs[n // 2]
    nodes = flat_nodes.copy()
    moving = nodes[:, 0] < crease - 1e-9
    nodes[moving, 0] = 2 * crease - nodes[moving, 0]
    nodes[moving, 2] += 0.006
    m = fold_metrics(nodes, flat_nodes, grid_triangles(n), n)
    assert m.fold_performance == pytest.approx(expected, abs=0.002) and m.layer_pass_through == 0.0


def test_drift_counts_only_the_half_that_should_stay():
    moved_only = folded(0.006)                         # the moving half went everywhere, the other stayed
    assert stationary_drift(moved_only, flat(), N) == 0.0
    slid = flat() + np.array([0.02, 0.0, 0.0])          # the whole cloth slid 2 cm
    assert stationary_drift(slid, flat(), N) == pytest.approx(0.02)
    assert stationary_drift(slid, flat(), N, "rows", "high") == pytest.approx(0.02)


def _wrapped(s, radius, centre_z):
    """A node `s` along the cloth from the crease, on the half that moves, laid over by an
    ideal fold: round a half circle of `radius` (centred `centre_z` up), then back flat."""
    arc = np.minimum(s, np.pi * radius) / radius
    on_arc = s <= np.pi * radius
    u = np.where(on_arc, -radius * np.sin(arc), s - np.pi * radius)
    z = np.where(on_arc, centre_z - radius * np.cos(arc), centre_z + radius)
    return u, z


@pytest.mark.parametrize("ply_m, first, second", [(0.006, 0.933, 0.869), (0.004, 0.955, 0.911)])
def test_an_ideal_second_fold_scores_lower_than_an_ideal_first_one(ply_m, first, second):
    """The measure's ceiling for plies of real thickness (two collision margins: 6 mm for
    fold_towel's 3 mm): an inextensible towel folded ideally, each crease a half circle.
    A second fold wraps the outer ply round three plies' thickness, so its moved nodes land
    short of their partners by pi x 1.5 plies and three plies up: the best a second fold of
    this towel can score is 0.869, against 0.933 for the first (docs/folding.md)."""
    nodes = flat()
    half = nodes[:, 0] < 0                      # fold 1: the low-x half over the high
    once = nodes.copy()
    once[half, 0], once[half, 2] = _wrapped(-nodes[half, 0], ply_m / 2, 0.005 + ply_m / 2)
    half = nodes[:, 1] < 0                      # fold 2: the low-y half over the high
    twice = once.copy()
    depth = once[half, 2] - 0.005               # 0 for the ply under, one ply for the one over it
    twice[half, 1], twice[half, 2] = _wrapped(-nodes[half, 1], 1.5 * ply_m - depth, 0.005 + 1.5 * ply_m)
    m1 = fold_metrics(once, nodes, grid_triangles(N), N, "columns", "low")
    m2 = fold_metrics(twice, once, grid_triangles(N), N, "rows", "low")
    assert m1.fold_performance == pytest.approx(first, abs=0.002) and m1.layer_pass_through == 0.0
    assert m2.fold_performance == pytest.approx(second, abs=0.002) and m2.layer_pass_through == 0.0


def test_the_error_by_row_says_which_rows_land_short_past_or_aside():
    before = flat()
    on_top = mirror_error_by_row(folded(0.006), before, N)
    assert on_top == pytest.approx(np.tile([0.006, 0.0, 0.0, 0.006], (N // 2, 1)))
    moved, partners = mirror_pairs(N, "columns", "low")
    past = folded(0.006)
    past[moved] += [0.02, 0.0, 0.0]       # the flap carried 2 cm too far, the high half's way
    assert mirror_error_by_row(past, before, N)[:, 1] == pytest.approx(0.02)
    edge = folded(0.006)
    edge[0::N] += [-0.05, 0.03, 0.0]      # column 0, the moving edge: 5 cm short, 3 cm aside
    rows = mirror_error_by_row(edge, before, N)
    assert rows[0, 1:3] == pytest.approx([-0.05, 0.03]) and rows[1:, 1:3] == pytest.approx(0.0)
    m = fold_metrics(edge, before, grid_triangles(N), N)
    assert (m.edge_row_error_m, m.shift_along_fold_m, m.offset_along_line_m) == pytest.approx(
        (rows[0, 0], -0.01, 0.006))


def test_mesh_crossings_see_a_cloth_that_went_through_itself():
    tris = grid_triangles(N)
    assert mesh_crossings(flat(), tris) == 0.0
    assert mesh_crossings(folded(0.006), tris) == 0.0     # laid on top: no edge through a triangle
    # The laid half tilted down through the other: its edges meet the lower half's triangles.
    moved, partners = mirror_pairs(N, "columns", "low")
    through = folded(0.006)
    through[moved, 2] += 0.03 - 0.5 * (flat()[partners, 0] - flat()[partners, 0].min())
    assert mesh_crossings(through, tris) > 0.05
    assert fold_metrics(through, flat(), tris, N).mesh_crossings == mesh_crossings(through, tris)
