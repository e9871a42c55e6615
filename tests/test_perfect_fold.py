"""The perfect hand (app.sim.perfect_fold) and what it gets from the fold task's towel
(`run.py bench fold_ceiling`): the geometry of its turn, which nodes it holds, and the
fold judge on its folds, which fails them the way real folds fail."""
import numpy as np
import pytest

from app.bench.fold_ceiling_bench import FOLD_1, perfect_folds
from app.sim.perfect_fold import fold_frame, held_nodes, turned

N, CELL = 10, 0.30 / 9


def _flat(z=0.003):
    j, i = np.divmod(np.arange(N * N), N)
    return np.column_stack([0.30 + i * CELL, -0.15 + j * CELL, np.full(N * N, z)])


def test_half_a_turn_mirrors_a_node_across_the_fold_line_and_the_axis_height():
    nodes = _flat()
    frame = fold_frame(nodes, N, *FOLD_1, origin_z=0.012)
    moved = held_nodes(nodes, N, *FOLD_1, "all")
    assert len(moved) == N * N // 2
    end = turned(nodes[moved], frame, np.pi)
    partner = nodes[[j * N + (N - 1 - i) for j, i in zip(*np.divmod(moved, N))]]
    np.testing.assert_allclose(end[:, :2], partner[:, :2], atol=1e-9)
    np.testing.assert_allclose(end[:, 2], 2 * 0.012 - 0.003)       # 2h - z: 21 mm up
    quarter = turned(nodes[moved], frame, np.pi / 2)                  # up and over, never under
    assert (quarter[:, 2] > 0.012).all()


def test_the_hand_holds_the_half_its_edge_row_or_the_middle_of_one_line_one_node_per_ply():
    nodes = _flat()
    edge = held_nodes(nodes, N, *FOLD_1, "edge")
    assert sorted(edge % N) == [0] * N                                # column 0: farthest from the line
    point = held_nodes(nodes, N, *FOLD_1, "point")
    assert sorted(point // N) == [4, 5] and (point % N == 0).all()    # the edge's two middle nodes
    inner = held_nodes(nodes, N, *FOLD_1, "point", rows_in=1)
    assert (inner % N == 1).all() and len(inner) == 2
    # Folded once, the edge of fold 2 holds two plies: its middle is one node of each.
    folded = nodes.copy()
    j, i = np.divmod(np.arange(N * N), N)
    near = i < N // 2
    folded[near] = nodes[j[near] * N + (N - 1 - i[near])] + [0, 0, 0.006]
    assert sorted(held_nodes(folded, N, "rows", "low", "point")) == [2, 7]
    with pytest.raises(ValueError, match="hand must be one of"):
        held_nodes(nodes, N, *FOLD_1, "claw")


def test_a_perfect_first_fold_passes_the_judge():
    # Measured, build and wheel alike: mirror 0.90, drift 3.9 mm, none through, 6.0 mm apart
    # (laid wholly over the other half, the layer rests even on the wheel, whose cloth
    # contact fails only where the laid half also touches the table: bench cloth_contact).
    fold = perfect_folds(N, None)["fold_1"]
    assert fold["passes"] and fold["mirror"] > 0.85 and fold["drift_mm"] < 10
    assert fold["through"] == 0 and 4 < fold["separation_mm"] < 8


def test_the_same_fold_fails_with_self_collision_off_and_when_let_go_high():
    # Without self-collision the laid half sinks into the other, and the mirror measure
    # alone scores it higher (0.916: the layers merged, 0 mm apart); a bar let go 8 cm up
    # (axis 40 mm) drops the edge in a heap (mirror 0.55, 20% through on the build, 54% on
    # the wheel, drift 36 mm).
    sunk = perfect_folds(N, None, self_collision=False)["fold_1"]
    assert not sunk["passes"] and sunk["separation_mm"] < 2 and sunk["mirror"] > 0.85
    dropped = perfect_folds(N, None, fold_1_hand=("edge", 0.040, 0))["fold_1"]
    assert not dropped["passes"] and dropped["mirror"] < 0.7
