"""A steady-wind estimate from what an autopilot measures: ground velocity, heading, air speed.

The wind is the difference between the ground velocity and the air velocity,
w = v_g − V_a (cos ψ, sin ψ) (math frame: x East, y North, ψ the heading CCW from East). Each
measurement of it is noisy; :class:`WindEstimator` low-passes it with a first-order filter of
time constant τ, exact for any update interval Δt:

    ŵ ← ŵ + α (w_meas − ŵ),        α = 1 − exp(−Δt/τ)

(the first valid update starts ŵ at that measurement). With white measurement noise of standard
deviation σ per wind component and a fixed Δt the estimate's steady standard deviation is
σ √(α / (2 − α)) ≈ σ √(Δt / 2τ); a step in the true wind is followed with time constant τ. The
estimate is what a wind-correcting law needs: ``Glass(..., wind=tuple(est.wind))`` (or its
packed parameters ``lp[3:5]``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["WindEstimator"]


class WindEstimator:
    """First-order wind estimate from ground velocity, heading and air speed (module docstring).

    Parameters
    ----------
    tau : float
        Time constant τ [s], > 0.
    """

    __slots__ = ("tau", "_w", "_t")

    def __init__(self, tau: float = 5.0) -> None:
        tau = float(tau)
        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(f"tau must be a finite number > 0 [s], got {tau!r}")
        self.tau = tau
        self.reset()

    def reset(self, *, keep_estimate: bool = False) -> None:
        """Forget the estimate (the next update starts it afresh); ``keep_estimate``: forget
        only the time of the last update (the next valid update is not filtered, it only
        restarts the clock, so a time that jumps back, e.g. a new flight from t = 0, is
        accepted)."""
        if not keep_estimate:
            self._w: tuple[float, float] | None = None
        self._t = math.nan

    @property
    def ready(self) -> bool:
        """True once a valid measurement has started the estimate."""
        return self._w is not None

    @property
    def wind(self) -> tuple[float, float]:
        """The estimate (w_x, w_y) [m/s]; (0, 0) before the first valid update."""
        return (0.0, 0.0) if self._w is None else self._w

    def update(self, t: float, ground_velocity: Sequence[float], heading: float,
               airspeed: float) -> tuple[float, float]:
        """One measurement: time ``t`` [s], ground velocity (v_x, v_y) [m/s], heading ψ [rad,
        CCW from East], air speed V_a [m/s] (≥ 0). Returns the estimate (w_x, w_y) [m/s].

        A measurement with a non-finite entry, a negative air speed or a time not after the
        last update is ignored (the estimate is returned unchanged).
        """
        vx, vy = float(ground_velocity[0]), float(ground_velocity[1])
        t, psi, va = float(t), float(heading), float(airspeed)
        if not all(math.isfinite(v) for v in (t, vx, vy, psi, va)) or va < 0.0:
            return self.wind
        mx = vx - va * math.cos(psi)
        my = vy - va * math.sin(psi)
        if self._w is None:
            self._w = (mx, my)
        elif math.isnan(self._t):  # kept estimate after a reset: restart the clock only
            pass
        else:
            if not t > self._t:
                return self._w
            a = -math.expm1(-(t - self._t) / self.tau)
            self._w = (self._w[0] + a * (mx - self._w[0]), self._w[1] + a * (my - self._w[1]))
        self._t = t
        return self._w
