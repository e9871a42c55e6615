"""Tug-of-war: lateral compliance lowers the force a 1 cm pull puts in a held rod."""
from types import SimpleNamespace

from app.experiments import tug_stress


def test_rod_force_orders_none_above_one_sided_above_both():
    result = tug_stress.run(SimpleNamespace(seeds=1, workers=2))
    peak = result["peak_force_n"]
    assert peak["none"] > max(peak["puller_only"], peak["receiver_only"])
    assert min(peak["puller_only"], peak["receiver_only"]) > peak["both"] > 0.2
    assert all(fraction == 1.0 for fraction in result["held_fraction"].values())  # never dropped
    assert not result["errors"]
