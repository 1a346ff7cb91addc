"""The vehicle-model protocol: compiled dynamics driven by a guidance command.

A vehicle owns two compiled kernels::

    pose(vp, s) -> (x, y, chi, speed)
    rhs(vp, t, s, u, sdot, aux) -> (turn_rate, saturated)

``vp`` are its packed parameters, ``s`` its state vector (the first two entries are always the
planar position x, y [m]). ``u`` is the guidance input assembled by the simulator::

    u = [chi_d, chi_d_rate, rate_native, e, gamma, d, r1]

(course command [rad] and its rate [rad/s] — or, for rate-native laws, the current course and a
turn-rate command —, then the standoff error [m], LOS angle [rad], range [m] and the curve's
r'(γ) [m/rad] the autopilot may use, e.g. for ė = ḋ − r'(γ) γ̇). ``rhs`` writes the state
derivative into ``sdot`` and ``n_aux`` vehicle-specific outputs
into ``aux`` (e.g. tilt, rotor speeds), and returns the actual course rate χ̇ [rad/s] and a flag
(1.0/0.0) telling whether a rate limit is active, or −1.0 when the vehicle is lost (e.g. a
quadrotor turned over): the simulator then stops the run with status ``lost-control``.
Vehicles never import a law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["Vehicle", "U_CHI_D", "U_RATE", "U_RATE_NATIVE", "U_E", "U_GAMMA", "U_D", "U_R1",
           "U_LEN"]

U_CHI_D, U_RATE, U_RATE_NATIVE, U_E, U_GAMMA, U_D, U_R1 = range(7)
U_LEN = 7


@dataclass(frozen=True)
class Vehicle:
    """Base class of vehicle models.

    Attributes
    ----------
    speed : float
        Nominal ground speed V [m/s].
    """

    speed: float = 20.0

    name: ClassVar[str] = "vehicle"
    pose_kernel: ClassVar[Any] = None
    rhs_kernel: ClassVar[Any] = None
    state_names: ClassVar[tuple[str, ...]] = ()
    aux_names: ClassVar[tuple[str, ...]] = ()
    #: True when the vehicle follows a course command exactly (χ = χ_d, no course state).
    ideal_course: ClassVar[bool] = False
    #: True when ``rhs`` reads the geometry entries of ``u`` (e, γ, d, r'); the simulator then
    #: fills them at every Runge–Kutta stage, otherwise only at step ends
    uses_geometry: ClassVar[bool] = True

    def params(self) -> NDArray[np.float64]:
        """Packed parameters for the compiled kernels."""
        raise NotImplementedError

    @classmethod
    def reads_command_rate(cls, vp: NDArray[np.float64]) -> bool:
        """Whether ``rhs`` reads the command's rate ``u[1]`` for any row of packed parameters
        ``vp`` (shape (N, n_params)) when driven by a course law.

        True by default (safe); a vehicle that provably ignores it (e.g. a course loop without
        feed-forward) returns False, and the simulator then skips the law's rate computation at
        the inner Runge–Kutta stages (rate-native laws always pass it).
        """
        return True

    def initial_state(self, position, course: float, course_command: float) -> NDArray[np.float64]:
        """State vector at t = 0 for a start at ``position`` with ``course`` [rad]."""
        raise NotImplementedError

    def default_dt(self) -> float:
        """Integration step [s] the simulator uses when none is given."""
        return 0.01

    def turn_rate_limit(self) -> float:
        """Course-rate limit ω_max [rad/s] (``inf`` if none)."""
        return float("inf")

    def extra_summary(self, result: Any, i: int) -> dict[str, Any]:
        """Vehicle-specific summary metrics of run ``i`` of a :class:`SimResult` (default none)."""
        return {}

    def describe(self) -> dict[str, Any]:
        """Parameters as a plain dict."""
        return {"model": self.name, "speed": float(self.speed)}
