"""Your own update rule, from a file or a module, wherever a built-in rule name is taken."""

from __future__ import annotations

import json
import multiprocessing
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dressing_sim.cli import main
from dressing_sim.dressing.trial import TrialConfig
from dressing_sim.errors import ConfigError, InvalidName
from dressing_sim.optim.rules import Momentum, make_rule, resolve_rule, rule_source
from dressing_sim.synthetic.benchmark import SyntheticConfig, run_benchmark

EXAMPLE = Path(__file__).resolve().parents[1] / "experiments" / "rules" / "nesterov.py"
SPEC = f"{EXAMPLE}:Nesterov"


def test_the_example_nesterov_rule_by_hand() -> None:
    rule = make_rule(SPEC, learning_rate=0.1, beta1=0.5)  # beta1: not its field, ignored
    g1, g2 = np.array([0.3, -0.4]), np.array([1.0, 1.0])
    delta1, s1 = rule.step(rule.init_state(2), g1, 1)
    # u1 = 0.1 g1 = (0.03, -0.04); delta1 = 0.9 u1 + 0.1 g1 = (0.057, -0.076)
    np.testing.assert_allclose(s1["u"], [0.03, -0.04], atol=1e-15)
    np.testing.assert_allclose(delta1, [0.057, -0.076], atol=1e-15)
    # u2 = 0.9 u1 + 0.1 g2 = (0.127, 0.064); delta2 = 0.9 u2 + 0.1 g2 = (0.2143, 0.1576)
    delta2, _ = rule.step(s1, g2, 2)
    np.testing.assert_allclose(delta2, [0.2143, 0.1576], atol=1e-15)
    # Classical momentum steps by u2; the look-ahead adds mu times the change of velocity.
    classic, _ = Momentum(learning_rate=0.1).step(s1, g2, 2)
    np.testing.assert_allclose(delta2 - classic, 0.9 * np.array([0.097, 0.104]), atol=1e-15)


def test_a_module_rule_and_the_same_class_twice(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "myrules.py").write_text(
        textwrap.dedent(
            """
            from dataclasses import dataclass
            from typing import ClassVar
            from dressing_sim import UpdateRule

            @dataclass(frozen=True, kw_only=True)
            class Sign(UpdateRule):
                name: ClassVar[str] = "sign"
                def step(self, state, g, t):
                    return self.learning_rate * (g > 0) - self.learning_rate * (g < 0), {}

            class NotARule:
                pass
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    cls = resolve_rule("myrules:Sign")
    assert cls.name == "sign"
    delta, _ = make_rule("myrules:Sign", learning_rate=0.5).step({}, np.array([2.0, -3.0]), 1)
    np.testing.assert_array_equal(delta, [0.5, -0.5])
    # A file is executed once per process, however often it is named.
    assert resolve_rule(SPEC) is resolve_rule(SPEC)
    source = rule_source(SPEC)
    assert source is not None and source["file"] == "nesterov.py" and len(source["sha256"]) == 64
    assert rule_source("adam") is None
    with pytest.raises(ConfigError, match="not a subclass"):
        resolve_rule("myrules:NotARule", "optimiser")


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ("adamw", "MODULE:CLASS, FILE.py:CLASS"),
        ("no_such_module_here:Rule", "cannot import module"),
        ("missing.py:Rule", "rule file 'missing.py' does not exist"),
        (f"{EXAMPLE}:Nesterow", "Nesterov"),  # lists the rules the file does define
        ("dressing_sim.optim.rules:UpdateRule", "abstract"),
        ("dressing_sim.optim.rules:make_rule", "not a subclass"),
        ("dressing_sim:", "MODULE:CLASS"),
    ],
)
def test_bad_rule_names_name_the_field_and_what_is_valid(spec: str, needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        TrialConfig(optimiser=spec)
    assert err.value.field == "optimiser"
    assert needle in str(err.value)


def test_a_file_that_fails_to_import_is_a_config_error(tmp_path: Path) -> None:
    bad = tmp_path / "broken.py"
    bad.write_text("raise RuntimeError('typo in my rule')\n")
    with pytest.raises(ConfigError, match="typo in my rule") as err:
        SyntheticConfig(methods=("adam", f"{bad}:Rule"))
    assert err.value.field == "methods"
    assert not isinstance(err.value, InvalidName)


def _resolve_in_child(spec: str) -> str:
    return resolve_rule(spec).name


def test_a_file_rule_loads_in_spawned_workers() -> None:
    # dress and experiment run trials in spawned processes, which see only the name.
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        assert pool.map(_resolve_in_child, [SPEC]) == ["nesterov"]


def test_own_rule_beside_the_built_ins_in_the_synthetic_benchmark(tmp_path: Path) -> None:
    config = SyntheticConfig(pairs=3, methods=("momentum", SPEC), jobs=1)
    records = run_benchmark(config, config.load_pairs())
    assert [r["method"] for r in records] == ["momentum"] * 3 + [SPEC] * 3
    again = run_benchmark(config, config.load_pairs())
    assert [r["error"] for r in records] == [r["error"] for r in again]  # deterministic
    out = tmp_path / "syn"
    code = main(["synthetic", "--pairs", "2", "--methods", SPEC, "--out", str(out), "--no-figures"])
    assert code == 0
    saved = json.loads((out / "config.json").read_text())["config"]
    assert saved["methods"] == [SPEC]
    assert saved["own_rules"][0]["class"] == "Nesterov"
    assert SPEC in (out / "table1.md").read_text()


@pytest.mark.parametrize(
    "args",
    [
        ["dress", "--optimiser", "missing.py:Rule"],
        ["experiment", "--extra-optimisers", "adam", "no_such_module_here:Rule"],
    ],
)
def test_the_cli_rejects_a_bad_rule_before_anything_runs(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "optimiser" in err[0]
    assert not out.exists()
