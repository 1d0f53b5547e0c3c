"""The hand tracker between a steady hand and ``u_H``: the operator profile ``tracker_noise``.

Why and how: :class:`TrackerJitter`; the measurement it reads: :mod:`sim_operator.tracker_noise`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from we_common.twist_shaping import TwistShaping

from sim_operator.errors import SimOperatorError
from sim_operator.tracker_noise import TrackerNoise

__all__ = ["TrackerJitter"]

FloatArray = npt.NDArray[np.float64]


class TrackerJitter:
    """The hand tracker between a steady hand and ``u_H``: measured jitter, dead band, limits.

    **Jitter.** Per axis ``i`` of ``u_H = [vx, vy, vz, wx, wy, wz, g]`` (m/s, rad/s, m/s, base
    frame), a first-order autoregressive (AR(1)) sequence over the tracker's frames ``k`` at its
    frame rate ``f`` (``rate_hz`` of the measurement, 30 Hz)::

        n_k = ρ_i n_{k-1} + σ_i sqrt(1 - ρ_i²) ε_k,    ε_k ~ N(0, 1) independent,

    stationary from the first frame, with ``σ_i`` the measured raw standard deviation (before the
    dead band, sensor-noise condition) and ``ρ_i = 1 - s_i² / (2 σ_i²)`` its lag-1 correlation
    (:meth:`~sim_operator.tracker_noise.JitterStats.lag1_correlation`, ``s_i`` the std of the
    per-step change), all read from the measurement, none written here. So the jitter has the
    measured std and the measured per-step change of every axis.

    Why AR(1): the measurement gives two numbers per axis, std and lag-1 correlation, and AR(1)
    is the one Gauss-Markov model that reproduces both for any ``ρ`` in (-1, 1); a model with more
    parameters (ARMA) would be fitted to nothing. White pose noise differentiated fixes
    ``ρ = -1/2`` and a first-order moving average cannot go below ``-1/2``, while the measured
    ``ρ`` runs from -0.09 to -0.55 (wx). It is also the operator's Ornstein-Uhlenbeck tremor with
    the sign of the correlation free. Not reproduced, as not measured: correlation beyond lag 1,
    between axes, and the shape of the distribution (Gaussian here; the measurement pools eight
    hands of different jitter, whose mixture has heavier tails, so the dead band lets less of the
    Gaussian through than of the measured jitter).

    **Sampling.** At a control tick at time ``t`` (s) the tracker has published frame
    ``floor(t f)``; when ``m`` frames have passed since the last tick, the sequence advances in one
    exact step (``ρ^m`` and ``sqrt(1 - ρ^{2m})``), and holds when none has: the jitter is the
    tracker's at any control rate.

    **Dead band and limits.** :meth:`publish` is the hand tracker's own shaping after its gains,
    :class:`we_common.twist_shaping.TwistShaping`, at its defaults (the hand tracker node's
    defaults): the operator's command and the measured jitter are already robot-frame values
    after the gains, and the dead band and limits apply there.
    """

    def __init__(
        self,
        noise: TrackerNoise,
        rng: np.random.Generator,
        shaping: TwistShaping | None = None,
    ) -> None:
        raw = noise.sensor_noise.raw
        self.sigma = np.array(raw.std, dtype=np.float64)
        rho = np.array(raw.lag1_correlation(), dtype=np.float64)
        rho[self.sigma == 0.0] = 0.0  # an axis without jitter has no correlation
        if not np.all(np.abs(rho) < 1.0):
            raise SimOperatorError(
                f"tracker noise lag-1 correlations {rho.tolist()} must lie in (-1, 1)"
            )
        self.rho = rho
        self.rate_hz = float(noise.rate_hz)
        if not self.rate_hz > 0.0:
            raise SimOperatorError(f"tracker noise rate_hz={self.rate_hz!r} must be > 0")
        self.shaping = shaping if shaping is not None else TwistShaping()
        self._rng = rng
        self._frame: int | None = None
        self._value = np.zeros(len(self.sigma))

    def jitter(self, t: float) -> FloatArray:
        """The jitter (7,) of the tracker's newest frame at time ``t`` (s; not decreasing)."""
        frame = math.floor(t * self.rate_hz + 1e-6)
        if self._frame is None:
            self._value = self.sigma * self._rng.standard_normal(len(self.sigma))
        elif frame < self._frame:
            raise SimOperatorError(f"tracker jitter at t={t!r} s is before its last frame")
        elif frame > self._frame:
            a = self.rho ** (frame - self._frame)
            noise = self._rng.standard_normal(len(self.sigma))
            self._value = a * self._value + self.sigma * np.sqrt(1.0 - a * a) * noise
        self._frame = frame
        return self._value.copy()

    def publish(self, u: npt.ArrayLike) -> FloatArray:
        """``u`` (7,) as the tracker publishes it: its dead band, then its limits."""
        u = np.asarray(u, dtype=np.float64)
        twist = self.shaping.twist(u[:3], u[3:6])
        return np.concatenate([twist, [self.shaping.gripper(float(u[6]))]])
