"""Force-resistance detection from the wrist force sensor (paper Section IV-B).

Conventions
-----------
* Input. A MuJoCo ``force`` sensor on the wrist site gives the force the sensor's body
  (the gripper) receives from its parent (the arm), in the site frame. The caller rotates
  it into the world frame, which is also the robot base frame (:func:`to_world`), and
  passes that vector as ``reading`` (N). At rest the reading is the weight of everything
  below the sensor (gripper + jacket), pointing up.
* Tare. ``tared = reading - tare``, where the tare is the mean of static readings.
* Signs. An external force ``e`` on the gripper (from the person, through the cloth) is
  balanced by the parent, so the reading changes by ``-e``: the external force is
  ``-tared``. The paper's gripper-force axes are the negative of the robot axes, so the
  paper's force vector ``g`` equals ``tared`` and points from where the path should be
  towards where it is. Example: a path running below the arm is pushed up by it, the
  external force is up, the reading's z drops, ``g`` points down, and Algorithm 1's
  update (which subtracts a multiple of ``g``) raises the path.
* Detection. Combined force ``f = |g|``. With per-step differences ``Δf(t) = f(t) - f(t-1)``
  and ``Δg(t) = g(t) - g(t-1)``, over a moving window of the last N samples
  ``F = Σ Δf = f(t) - f(t-N)`` and ``(Fx, Fy, Fz) = Σ Δg = g(t) - g(t-N)``. The sums
  telescope, so F detects a *change* of force within N samples (0.15 s at 100 Hz), not
  a sustained load. Resistance when ``|F| > threshold`` (tau_f), or with ``detect="rising"``
  only when ``F > threshold``. The telescoped form is what is computed: it is exact up to
  one rounding and does not drift.
* Direction. A resistance's vector is ``(Fx, Fy, Fz)``, as in the paper. When the load lets
  go (F < 0) that change points against the load, so Algorithm 1 moves the path the wrong
  way; ``direction="signed"`` turns it by the sign of F.
* Warm-up. Right after a tare the window is empty; the value before the first sample is
  the tared zero (``g = 0``, ``f = 0``), so a step straight after a tare is detected at
  its first sample. Before any tare, the tare is zero.
* Restart. :meth:`ForcePipeline.restart` empties the window before a new watched motion and
  takes a given sample (normally the latest) as the value before the next one, so a load
  that is already there (the cloth resting on the arm) is not a change; restarting with no
  sample falls back to the tared zero.
* Noise. Optional seeded white Gaussian noise (``noise_std`` per axis) is added to every
  reading, including the readings given to :meth:`ForcePipeline.tare`, because MuJoCo's
  sensor ``noise`` attribute does not change readings. Same seed and inputs give bitwise
  equal outputs.

At 100 Hz and N = 15 (the paper's values), a step of size s is detected at its first
sample when s > tau_f, and a ramp is detected only when its slope exceeds
``tau_f * rate_hz / N`` (33 N/s for the defaults).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressing_sim._checks import integer, real
from dressing_sim.errors import ConfigError, InvalidName, SimulationUnstable

FloatArray = NDArray[np.float64]

#: Values of ``ForceConfig.detect``.
DETECT_MODES: tuple[str, ...] = ("both", "rising")

#: Values of ``ForceConfig.direction``.
DIRECTIONS: tuple[str, ...] = ("change", "signed")

#: Per-axis noise (N, standard deviation) of a realistic wrist force/torque sensor on a
#: moving arm. Basis (approximate): commercial 6-axis wrist sensors specify about 0.03-0.1 N
#: force noise at rest (for example Robotiq FT 300: 0.1 N; OnRobot HEX: about 0.035 N); we
#: take about 3x that to allow for arm vibration and cable noise during motion. Baxter's own
#: endpoint force, estimated from its series-elastic joint torques, is much noisier (several
#: N) and is not what this models. At this level the windowed F of noise alone stays below
#: about 1.5 N over 200 000 samples, well under tau_f = 5 N.
NOISE_LEVEL: float = 0.3


@dataclass(frozen=True, kw_only=True)
class ForceConfig:
    """Sampling, window and threshold of the resistance detector."""

    rate_hz: float = 100.0
    """Sampling rate of the force readings (Hz); 1-1000. The paper reads at 100 Hz."""
    window: int = 15
    """Moving-window length N (samples); >= 1. The paper uses 15."""
    threshold: float = 5.0
    """Resistance threshold tau_f on |F| (N); finite and > 0. The paper uses 5 N."""
    noise_std: float = 0.0
    """Per-axis white Gaussian sensor noise added to each reading (N); finite, >= 0 and at
    most 100. See NOISE_LEVEL for a realistic value."""
    noise_seed: int = 0
    """Seed of the noise generator (dimensionless); an integer >= 0."""
    detect: str = "both"
    """Which changes count as resistance: "both" (|F| > threshold, the paper's test, so a
    force that drops also counts) or "rising" (F > threshold: only a growing force)."""
    direction: str = "change"
    """Which way a resistance's force vector points: "change" ((Fx, Fy, Fz), the paper's) or
    "signed" ((Fx, Fy, Fz) times the sign of F, so that a falling force, the load letting go,
    points the way the load pushed rather than against it). The same as "change" with
    detect="rising", where F is always positive."""

    def __post_init__(self) -> None:
        real("rate_hz", self.rate_hz, 1.0, 1000.0, "Hz")
        integer("window", self.window, 1, unit="samples")
        real("threshold", self.threshold, 0.0, unit="N", lo_open=True)
        real("noise_std", self.noise_std, 0.0, 100.0, "N")
        integer("noise_seed", self.noise_seed, 0)
        if self.detect not in DETECT_MODES:
            raise InvalidName("detect", str(self.detect), DETECT_MODES)
        if self.direction not in DIRECTIONS:
            raise InvalidName("direction", str(self.direction), DIRECTIONS)

    def level(self, F: ArrayLike) -> FloatArray:
        """What the threshold is compared with: F itself ("rising") or |F| ("both")."""
        F = np.asarray(F, dtype=np.float64)
        return F if self.detect == "rising" else np.abs(F)

    def vector(self, F: float, F_axes: ArrayLike) -> FloatArray:
        """The force vector of a resistance detected on the windowed F and (Fx, Fy, Fz)."""
        axes = np.array(F_axes, dtype=np.float64)
        return -axes if self.direction == "signed" and F < 0.0 else axes

    def exceeds(self, F: float, limit: float | None = None) -> bool:
        """Is a windowed value F a resistance against ``limit`` (default: the threshold)?"""
        return bool(self.level(F) > (self.threshold if limit is None else limit))

    @property
    def dt(self) -> float:
        """Time between samples (s)."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, eq=False)
class ForceSample:
    """One processed force sample."""

    index: int
    """Sample number since the last tare, 0 for the first sample."""
    reading: FloatArray
    """(3,) reading as given plus noise (N, world frame)."""
    g: FloatArray
    """(3,) tared force in the paper's gripper-force axes, equal to ``reading - tare`` (N)."""
    f: float
    """Combined force |g| (N)."""
    F: float
    """Windowed combined-force difference f(t) - f(t-N) (N)."""
    F_axes: FloatArray
    """(3,) windowed per-axis differences g(t) - g(t-N) (N)."""
    resistance: bool
    """True when |F| > threshold."""


def to_world(reading_sensor_frame: ArrayLike, site_xmat: ArrayLike) -> FloatArray:
    """Rotate a sensor-frame vector into the world frame.

    ``site_xmat`` is the site's orientation as MuJoCo stores it in ``data.site_xmat``:
    a row-major (9,) array or a (3, 3) matrix whose columns are the site axes in world
    coordinates, so ``world = R @ v``.
    """
    v = np.asarray(reading_sensor_frame, dtype=np.float64)
    rot = np.asarray(site_xmat, dtype=np.float64)
    if v.shape != (3,):
        raise ConfigError("reading_sensor_frame", f"must have shape (3,); got {v.shape}")
    if rot.shape == (9,):
        rot = rot.reshape(3, 3)
    if rot.shape != (3, 3):
        raise ConfigError("site_xmat", f"must have shape (9,) or (3, 3); got {rot.shape}")
    return rot @ v


def _combined(g: FloatArray) -> FloatArray:
    # Written out per component so single and batched updates round identically.
    return np.sqrt(g[..., 0] * g[..., 0] + g[..., 1] * g[..., 1] + g[..., 2] * g[..., 2])


class ForcePipeline:
    """Tare, noise, windowed differences and the resistance test, sample by sample."""

    _FIELDS = ("reading", "g", "f", "F", "F_axes", "resistance")

    def __init__(self, config: ForceConfig) -> None:
        if not isinstance(config, ForceConfig):
            raise ConfigError("config", f"must be a ForceConfig; got {type(config).__name__}")
        self.config = config
        self._rng = np.random.default_rng(config.noise_seed)
        self._tare: FloatArray = np.zeros(3)
        self._ref_g: FloatArray = np.zeros(3)
        self._ref_f = 0.0
        self._reset()

    # -- state -------------------------------------------------------------------------
    def _reset(self) -> None:
        self._n = 0
        cap = 1024
        self._reading = np.empty((cap, 3))
        self._g = np.empty((cap, 3))
        self._f = np.empty(cap)
        self._F = np.empty(cap)
        self._F_axes = np.empty((cap, 3))
        self._resistance = np.empty(cap, dtype=bool)

    def _reserve(self, extra: int) -> None:
        need = self._n + extra
        cap = self._f.shape[0]
        if need <= cap:
            return
        while cap < need:
            cap *= 2
        for name in self._FIELDS:
            old = getattr(self, f"_{name}")
            new = np.empty((cap, *old.shape[1:]), dtype=old.dtype)
            new[: self._n] = old[: self._n]
            setattr(self, f"_{name}", new)

    def _noisy(self, readings: FloatArray) -> FloatArray:
        if self.config.noise_std == 0.0:
            return readings.copy()
        return readings + self._rng.normal(0.0, self.config.noise_std, size=readings.shape)

    @staticmethod
    def _as_readings(readings: ArrayLike, field: str) -> FloatArray:
        arr = np.asarray(readings, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr.reshape(1, -1)
        if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
            raise ConfigError(field, f"must have shape (3,) or (k, 3) with k >= 1; got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            bad = arr[~np.all(np.isfinite(arr), axis=1)][0]
            raise SimulationUnstable(f"wrist force reading is not finite: {bad.tolist()}")
        return arr

    # -- API ---------------------------------------------------------------------------
    @property
    def tare_value(self) -> FloatArray:
        """The static load subtracted from every reading (N, world)."""
        return self._tare.copy()

    def tare(self, readings: ArrayLike) -> None:
        """Set the static load to the mean of ``readings`` ((k, 3) or (3,), N, world).

        The readings get noise like any other, so k samples average it down. Resets the
        window and the sample index.
        """
        arr = self._noisy(self._as_readings(readings, "readings"))
        self._tare = arr.mean(axis=0)
        self.restart(None)

    def restart(self, reference: ForceSample | None) -> None:
        """Empty the window, keeping the tare; ``reference`` (a sample of this pipeline, or
        None for the tared zero) is the value before the next sample."""
        if reference is None:
            self._ref_g, self._ref_f = np.zeros(3), 0.0
        else:
            self._ref_g, self._ref_f = np.asarray(reference.g, dtype=float).copy(), reference.f
        self._reset()

    def update(self, reading: ArrayLike) -> ForceSample:
        """Process one sample (3,) (N, world) and return it.

        Raises:
            SimulationUnstable: the reading is not finite.
        """
        arr = np.asarray(reading, dtype=np.float64)
        if arr.shape != (3,):
            raise ConfigError("reading", f"must have shape (3,); got {arr.shape}")
        self._process(self._as_readings(arr, "reading"))
        i = self._n - 1
        return ForceSample(
            index=i,
            reading=self._reading[i].copy(),
            g=self._g[i].copy(),
            f=float(self._f[i]),
            F=float(self._F[i]),
            F_axes=self._F_axes[i].copy(),
            resistance=bool(self._resistance[i]),
        )

    def update_many(self, readings: ArrayLike) -> dict[str, np.ndarray]:
        """Process (k, 3) samples at once; same results, bitwise, as k calls of :meth:`update`.

        Returns the new samples as arrays keyed like :attr:`history`.
        """
        start = self._n
        self._process(self._as_readings(readings, "readings"))
        return self._slice(start, self._n)

    def _process(self, raw: FloatArray) -> None:
        k = raw.shape[0]
        self._reserve(k)
        a, b = self._n, self._n + k
        n = self.config.window
        reading = self._noisy(raw)
        g = reading - self._tare
        f = _combined(g)
        self._reading[a:b] = reading
        self._g[a:b] = g
        self._f[a:b] = f
        # Values N samples back; before the first sample, the reference (the tared zero
        # unless restarted on a sample).
        back = np.arange(a, b) - n
        past = back >= 0
        f_back = np.full(k, self._ref_f)
        g_back = np.tile(self._ref_g, (k, 1))
        f_back[past] = self._f[back[past]]
        g_back[past] = self._g[back[past]]
        F = f - f_back
        self._F[a:b] = F
        self._F_axes[a:b] = g - g_back
        self._resistance[a:b] = self.config.level(F) > self.config.threshold
        self._n = b

    def _slice(self, a: int, b: int) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {"index": np.arange(a, b)}
        for name in self._FIELDS:
            out[name] = getattr(self, f"_{name}")[a:b].copy()
        out["t"] = out["index"] * self.config.dt
        return out

    @property
    def count(self) -> int:
        """Samples processed since the last tare."""
        return self._n

    @property
    def history(self) -> dict[str, np.ndarray]:
        """Every sample since the last tare, for logging: ``index``, ``t`` (s since the
        tare), ``reading``, ``g``, ``f``, ``F``, ``F_axes``, ``resistance`` (copies)."""
        return self._slice(0, self._n)

    @property
    def peak_F(self) -> float:
        """Largest |F| since the last tare (N); 0 before any sample."""
        return float(np.max(np.abs(self._F[: self._n]))) if self._n else 0.0

    @property
    def peak_f(self) -> float:
        """Largest combined force f since the last tare (N); 0 before any sample."""
        return float(np.max(self._f[: self._n])) if self._n else 0.0
