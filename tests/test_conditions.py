import numpy as np
import pytest

from app.task_api.conditions import Condition, ConditionError, parse_overrides, resolve

CONDITIONS = (
    Condition("a", 0.5, 0.0, 1.0, "m", randomise=True),
    Condition("b", 2, 0, 5, randomise=True),
    Condition("on", True),
    Condition("mode", "both", choices=("both", "none")),
)


def test_randomised_values_come_from_the_seed():
    one = resolve(CONDITIONS, {}, np.random.default_rng(1))
    again = resolve(CONDITIONS, {}, np.random.default_rng(1))
    other = resolve(CONDITIONS, {}, np.random.default_rng(2))
    assert one == again and one != other
    assert 0.0 <= one["a"] <= 1.0 and one["on"] is True and one["mode"] == "both"


def test_setting_one_condition_does_not_shift_the_others():
    free = resolve(CONDITIONS, {}, np.random.default_rng(3))
    fixed = resolve(CONDITIONS, {"a": 0.9}, np.random.default_rng(3))
    assert fixed["a"] == 0.9 and fixed["b"] == free["b"]


def test_overrides_are_parsed_by_type():
    values = parse_overrides(CONDITIONS, ["a=0.25", "b=4", "on=off", "mode=none"])
    assert values == {"a": 0.25, "b": 4, "on": False, "mode": "none"}


@pytest.mark.parametrize("item, message", [
    ("a=2", "outside its range"),
    ("a=x", "not a valid float"),
    ("a=nan", "not a valid float"),
    ("b=1.5", "not a valid int"),
    ("on=maybe", "is not on or off \\(accepted: on, off"),
    ("mode=half", "not one of"),
    ("zzz=1", "unknown condition 'zzz'"),
    ("novalue", "expects name=value"),
])
def test_bad_values_are_refused_with_a_reason(item, message):
    with pytest.raises(ConditionError, match=message):
        parse_overrides(CONDITIONS, [item])


def test_overrides_given_in_python_take_the_condition_s_type_or_are_refused():
    """run_trial and batch specs pass values without parsing them from text."""
    values = resolve(CONDITIONS, {"a": 1, "b": 4.0, "on": np.bool_(False)}, np.random.default_rng(0))
    assert values["a"] == 1.0 and type(values["a"]) is float
    assert values["b"] == 4 and type(values["b"]) is int and values["on"] is False
    for name, value in (("b", 1.5), ("b", True), ("a", "0.5"), ("a", float("nan")), ("on", 1), ("mode", 3)):
        with pytest.raises(ConditionError, match="not a valid"):
            resolve(CONDITIONS, {name: value}, np.random.default_rng(0))


def test_bad_declarations_are_caught():
    with pytest.raises(ConditionError):
        Condition("x", 5.0, 0.0, 1.0).validate_declaration()
    with pytest.raises(ConditionError):
        Condition("y", "s", randomise=True).validate_declaration()
