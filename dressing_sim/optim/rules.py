"""Update rules for Algorithm 1: the paper's Adam and the four baselines of its Table I.

Each rule maps a detected force ``g`` (one value per axis) to a displacement ``delta``
that Algorithm 1 *subtracts* from the resisting point and from the segment's goal.

State is carried the way the paper writes it for Adam: every detection in iteration
``t`` starts from the state left by iteration ``t - 1`` (not from the previous
detection), and when the iteration ends the state becomes the mean, per key and per
axis, of the states computed at that iteration's detections. An iteration without
detections leaves the state unchanged. For the baselines this means:

- SGD carries no state.
- Momentum carries the velocity ``u``: ``u(n) = mu * u^{t-1} + lr * g(n)``; ``u^t`` is the mean.
- Adagrad carries the running sum of squares ``G``: ``G(n) = G^{t-1} + g(n)^2``; ``G^t`` is the
  mean, i.e. ``G^{t-1}`` plus the mean squared force of the iteration.
- RMSProp carries the mean square ``v``: ``v(n) = rho * v^{t-1} + (1 - rho) * g(n)^2``.
- Adam carries ``m`` and ``v`` and corrects their bias with the iteration counter ``t``.

Your own rule is a frozen, keyword-only dataclass subclass of :class:`UpdateRule` in any
module or ``.py`` file; every command that takes a rule name also takes ``MODULE:CLASS`` or
``FILE.py:CLASS`` (:func:`resolve_rule`). ``experiments/rules/nesterov.py`` is an example.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from pathlib import Path
from types import ModuleType
from typing import ClassVar

import numpy as np

from dressing_sim._checks import boolean, real
from dressing_sim.errors import ConfigError, InvalidName

State = dict[str, np.ndarray]
"""Per-axis state arrays of a rule, by name (e.g. ``{"m": ..., "v": ...}``)."""


@dataclass(frozen=True, kw_only=True)
class UpdateRule(ABC):
    """Base of all update rules; subclasses are frozen dataclasses of hyperparameters."""

    name: ClassVar[str]
    state_keys: ClassVar[tuple[str, ...]] = ()

    learning_rate: float = 0.1
    """Step size alpha: path units per unit of normalised force (Adam, Adagrad, RMSProp), per
    unit of force for SGD and momentum, whose step grows with the force."""

    def __post_init__(self) -> None:
        real("learning_rate", self.learning_rate, 0.0, lo_open=True)

    def init_state(self, dim: int) -> State:
        """The state before the first iteration: zeros per axis."""
        return {key: np.zeros(dim) for key in self.state_keys}

    @abstractmethod
    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        """One detection: the displacement to subtract and this detection's state.

        Args:
            state: the previous iteration's state (never modified).
            g: the detected force vector, one value per axis.
            t: the iteration counter, starting at 1.
        """

    def hyperparameters(self) -> dict[str, float | bool]:
        """The rule's hyperparameters by field name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, kw_only=True)
class SGD(UpdateRule):
    """Vanilla stochastic gradient descent: ``delta = lr * g``."""

    name: ClassVar[str] = "sgd"

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        return self.learning_rate * g, {}


@dataclass(frozen=True, kw_only=True)
class Momentum(UpdateRule):
    """Classical (Polyak) momentum: ``u = mu * u + lr * g``, ``delta = u``."""

    name: ClassVar[str] = "momentum"
    state_keys: ClassVar[tuple[str, ...]] = ("u",)

    momentum: float = 0.9
    """Momentum coefficient mu (dimensionless, in [0, 1))."""

    def __post_init__(self) -> None:
        super().__post_init__()
        real("momentum", self.momentum, 0.0, 1.0, hi_open=True)

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        u = self.momentum * state["u"] + self.learning_rate * g
        return u, {"u": u}


@dataclass(frozen=True, kw_only=True)
class Adagrad(UpdateRule):
    """Adagrad: ``G = G + g^2``, ``delta = lr * g / (sqrt(G) + eps)``."""

    name: ClassVar[str] = "adagrad"
    state_keys: ClassVar[tuple[str, ...]] = ("G",)

    eps: float = 1e-8
    """Denominator offset epsilon (force units)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        real("eps", self.eps, 0.0, lo_open=True)

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        big_g = state["G"] + g * g
        return self.learning_rate * g / (np.sqrt(big_g) + self.eps), {"G": big_g}


@dataclass(frozen=True, kw_only=True)
class RMSProp(UpdateRule):
    """RMSProp: ``v = rho * v + (1 - rho) * g^2``, ``delta = lr * g / (sqrt(v) + eps)``.

    As usually written (Tieleman & Hinton) it has no bias correction, so with rho = 0.99
    the first step is about ``lr / sqrt(1 - rho)`` = 10 x lr per axis. ``bias_correction``
    divides v by ``1 - rho^t`` as Adam does (a variant, off by default).
    """

    name: ClassVar[str] = "rmsprop"
    state_keys: ClassVar[tuple[str, ...]] = ("v",)

    decay: float = 0.99
    """Decay rate rho of the mean square (dimensionless, in [0, 1))."""
    eps: float = 1e-8
    """Denominator offset epsilon (force units)."""
    bias_correction: bool = False
    """Divide the mean square by ``1 - rho^t`` (not in the usual RMSProp)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        real("decay", self.decay, 0.0, 1.0, hi_open=True)
        real("eps", self.eps, 0.0, lo_open=True)
        boolean("bias_correction", self.bias_correction)

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        v = self.decay * state["v"] + (1.0 - self.decay) * g * g
        v_hat = v / (1.0 - self.decay**t) if self.bias_correction else v
        return self.learning_rate * g / (np.sqrt(v_hat) + self.eps), {"v": v}


@dataclass(frozen=True, kw_only=True)
class Adam(UpdateRule):
    """The paper's rule (Algorithm 1): Adam with bias correction by iteration counter t."""

    name: ClassVar[str] = "adam"
    state_keys: ClassVar[tuple[str, ...]] = ("m", "v")

    beta1: float = 0.9
    """Decay of the first moment (dimensionless, in [0, 1))."""
    beta2: float = 0.999
    """Decay of the second moment (dimensionless, in [0, 1))."""
    eps: float = 1e-8
    """Denominator offset epsilon (force units)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        real("beta1", self.beta1, 0.0, 1.0, hi_open=True)
        real("beta2", self.beta2, 0.0, 1.0, hi_open=True)
        real("eps", self.eps, 0.0, lo_open=True)

    def step(self, state: State, g: np.ndarray, t: int) -> tuple[np.ndarray, State]:
        m = self.beta1 * state["m"] + (1.0 - self.beta1) * g
        v = self.beta2 * state["v"] + (1.0 - self.beta2) * g * g
        m_hat = m / (1.0 - self.beta1**t)
        v_hat = v / (1.0 - self.beta2**t)
        return self.learning_rate * m_hat / (np.sqrt(v_hat) + self.eps), {"m": m, "v": v}


RULES: dict[str, type[UpdateRule]] = {
    rule.name: rule for rule in (SGD, Momentum, Adagrad, RMSProp, Adam)
}
"""The built-in rules by name, in the order of the paper's Table I."""


#: What a rule name may also be: your own rule class, by module or by file.
RULE_SPEC_FORMS = ("MODULE:CLASS", "FILE.py:CLASS")

_LOADED_FILES: dict[Path, ModuleType] = {}


def _load_file(given: Path, field: str) -> ModuleType:
    path = given.resolve()
    if path in _LOADED_FILES:
        return _LOADED_FILES[path]
    if not path.is_file():
        raise ConfigError(field, f"rule file {str(given)!r} does not exist")
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:12]
    name = f"_dressing_sim_rule_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ConfigError(field, f"cannot load {str(given)!r} as a Python module")
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs, so dataclasses and pickling can find the module by name.
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[name]
        raise ConfigError(field, f"importing {str(given)!r} failed: {err!r}") from None
    _LOADED_FILES[path] = module
    return module


def resolve_rule(spec: str, field: str = "method") -> type[UpdateRule]:
    """The rule class a name stands for.

    ``spec`` is a built-in name (``RULES``), or your own rule: ``package.module:Class``
    (importable from ``sys.path``) or ``path/to/file.py:Class`` (relative to the working
    directory). The class must be a concrete subclass of :class:`UpdateRule`.

    Raises:
        InvalidName: ``spec`` is neither a built-in name nor of the form MODULE:CLASS.
        ConfigError: the module or file cannot be imported, or the class is missing or is
            not a usable update rule; the message names ``field``.
    """
    if spec in RULES:
        return RULES[spec]
    where, sep, cls_name = spec.rpartition(":")
    if not sep or not where or not cls_name.isidentifier():
        raise InvalidName(field, spec, (*RULES, *RULE_SPEC_FORMS))
    if where.endswith(".py"):
        module = _load_file(Path(where), field)
    else:
        try:
            module = importlib.import_module(where)
        except Exception as err:
            raise ConfigError(field, f"cannot import module {where!r}: {err!r}") from None
    found = getattr(module, cls_name, None)
    if found is None:
        rules = sorted(
            k
            for k, v in vars(module).items()
            if inspect.isclass(v) and issubclass(v, UpdateRule) and not inspect.isabstract(v)
        )
        raise InvalidName(field, cls_name, [f"{where}:{k}" for k in rules])
    if not (inspect.isclass(found) and issubclass(found, UpdateRule)):
        raise ConfigError(field, f"{spec!r} is not a subclass of dressing_sim.UpdateRule")
    if inspect.isabstract(found):
        missing = ", ".join(sorted(found.__abstractmethods__))
        raise ConfigError(field, f"{spec!r} is abstract: it does not define {missing}")
    if not isinstance(getattr(found, "name", None), str):
        raise ConfigError(field, f"{spec!r} has no class attribute name (a str)")
    return found


def rule_source(spec: str) -> dict[str, str] | None:
    """Where your own rule's code is and its SHA-256, for the saved config; None if built-in."""
    if spec in RULES:
        return None
    cls = resolve_rule(spec)
    try:
        path = Path(inspect.getfile(cls)).resolve()
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except (OSError, TypeError):
        return {"spec": spec, "class": cls.__qualname__}
    return {"spec": spec, "class": cls.__qualname__, "file": path.name, "sha256": digest}


def make_rule(name: str, **hyperparameters: float | bool) -> UpdateRule:
    """Build a rule by name (see :func:`resolve_rule`); hyperparameters the rule does not have
    are ignored.

    Raises:
        InvalidName: ``name`` is not a built-in rule and not of the form MODULE:CLASS.
        ConfigError: your own rule cannot be loaded, or rejects a hyperparameter.
    """
    cls = resolve_rule(name)
    known = {f.name for f in fields(cls)}
    return cls(**{k: v for k, v in hyperparameters.items() if k in known})


def mean_state(states: list[State], previous: State) -> State:
    """The end-of-iteration state: the per-key mean over detections, or ``previous`` if none."""
    if not states:
        return previous
    return {key: np.mean([s[key] for s in states], axis=0) for key in previous}
