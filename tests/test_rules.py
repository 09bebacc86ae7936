"""Each update rule's first steps against values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.optim.rules import RULES, Adam, make_rule, mean_state

G1 = np.array([0.3, -0.4])


def test_sgd_is_learning_rate_times_force() -> None:
    delta, state = make_rule("sgd").step({}, G1, 1)
    np.testing.assert_allclose(delta, [0.03, -0.04], rtol=0, atol=1e-15)
    assert state == {}


def test_momentum_two_steps() -> None:
    rule = make_rule("momentum")
    delta1, s1 = rule.step(rule.init_state(2), G1, 1)
    np.testing.assert_allclose(delta1, [0.03, -0.04], atol=1e-15)
    # u2 = 0.9 * u1 + 0.1 * g2 = 0.9 * (0.03, -0.04) + 0.1 * (1, 1)
    delta2, _ = rule.step(s1, np.array([1.0, 1.0]), 2)
    np.testing.assert_allclose(delta2, [0.127, 0.064], atol=1e-15)


def test_adagrad_two_steps() -> None:
    rule = make_rule("adagrad")
    delta1, s1 = rule.step(rule.init_state(2), G1, 1)
    # G = g^2, so delta = 0.1 * g / |g| per axis
    np.testing.assert_allclose(delta1, [0.1, -0.1], rtol=1e-7)
    np.testing.assert_allclose(s1["G"], [0.09, 0.16], atol=1e-15)
    delta2, s2 = rule.step(s1, np.array([0.4, 0.3]), 2)
    # G2 = (0.09 + 0.16, 0.16 + 0.09) = 0.25 per axis: delta = 0.1 * g / 0.5
    np.testing.assert_allclose(delta2, [0.08, 0.06], rtol=1e-7)
    np.testing.assert_allclose(s2["G"], [0.25, 0.25], atol=1e-15)


def test_rmsprop_first_step_is_ten_times_the_learning_rate() -> None:
    rule = make_rule("rmsprop")
    delta, state = rule.step(rule.init_state(2), G1, 1)
    # v = 0.01 g^2, sqrt(v) = 0.1 |g|, delta = 0.1 g / (0.1 |g| + eps) = g / (|g| + 1e-7)
    np.testing.assert_allclose(delta, [0.3 / (0.3 + 1e-7), -0.4 / (0.4 + 1e-7)], rtol=1e-12)
    np.testing.assert_allclose(delta, [1.0, -1.0], rtol=1e-6)
    np.testing.assert_allclose(state["v"], [0.0009, 0.0016], atol=1e-15)


def test_rmsprop_bias_correction_variant() -> None:
    rule = make_rule("rmsprop", bias_correction=True)
    delta, _ = rule.step(rule.init_state(2), G1, 1)
    np.testing.assert_allclose(delta, [0.1, -0.1], rtol=1e-7)


def test_adam_two_steps_with_bias_correction() -> None:
    rule = Adam()
    delta1, s1 = rule.step(rule.init_state(1), np.array([1.0]), 1)
    # m = 0.1, v = 0.001, m_hat = 1, v_hat = 1: delta = 0.1 / (1 + 1e-8)
    np.testing.assert_allclose(s1["m"], [0.1], atol=1e-15)
    np.testing.assert_allclose(s1["v"], [0.001], atol=1e-15)
    np.testing.assert_allclose(delta1, [0.1 / (1 + 1e-8)], rtol=1e-12)
    delta2, s2 = rule.step(s1, np.array([0.5]), 2)
    m2 = 0.9 * 0.1 + 0.1 * 0.5  # 0.14
    v2 = 0.999 * 0.001 + 0.001 * 0.25  # 0.001249
    m_hat = m2 / (1 - 0.9**2)  # 0.7368421...
    v_hat = v2 / (1 - 0.999**2)  # 0.6248124...
    np.testing.assert_allclose(s2["m"], [m2], rtol=1e-12)
    np.testing.assert_allclose(delta2, [0.1 * m_hat / (math.sqrt(v_hat) + 1e-8)], rtol=1e-12)
    np.testing.assert_allclose(delta2, [0.09321796], rtol=1e-7)


def test_step_never_modifies_the_previous_state() -> None:
    for name in RULES:
        rule = make_rule(name)
        state = {k: np.full(2, 0.5) for k in rule.state_keys}
        rule.step(state, G1, 3)
        for value in state.values():
            np.testing.assert_array_equal(value, [0.5, 0.5])


def test_mean_state_averages_per_key_and_axis_and_keeps_previous_without_detections() -> None:
    prev = {"m": np.zeros(2), "v": np.ones(2)}
    a = {"m": np.array([1.0, 2.0]), "v": np.array([3.0, 4.0])}
    b = {"m": np.array([3.0, 0.0]), "v": np.array([1.0, 0.0])}
    out = mean_state([a, b], prev)
    np.testing.assert_array_equal(out["m"], [2.0, 1.0])
    np.testing.assert_array_equal(out["v"], [2.0, 2.0])
    assert mean_state([], prev) is prev


@pytest.mark.parametrize(
    ("name", "field", "value"),
    [
        ("sgd", "learning_rate", -0.1),
        ("adam", "learning_rate", float("nan")),
        ("momentum", "momentum", 1.0),
        ("rmsprop", "decay", -0.5),
        ("adam", "beta2", 1.5),
        ("adagrad", "eps", 0.0),
        ("rmsprop", "bias_correction", 0),
        ("rmsprop", "bias_correction", "no"),
    ],
)
def test_bad_hyperparameters_name_the_field(name: str, field: str, value: object) -> None:
    with pytest.raises(ConfigError) as err:
        make_rule(name, **{field: value})
    assert err.value.field == field
    assert field in str(err.value)


def test_unknown_rule_lists_the_valid_names() -> None:
    with pytest.raises(InvalidName) as err:
        make_rule("lbfgs")
    message = str(err.value)
    for name in ("sgd", "momentum", "adagrad", "rmsprop", "adam"):
        assert name in message
