"""The OS4 cascade from Python: one call maps a guidance setpoint and a state to rotor commands.

A flight stack or another simulator can reuse the controller without the batch simulator::

    from glass_guidance.vehicles import OS4
    from glass_guidance.vehicles.os4_controller import OS4Controller, guidance_input

    ctrl = OS4Controller(OS4(speed=3.0, target_altitude=2.0))
    u = guidance_input(chi_d, chi_d_rate, e, gamma, d, r1)     # from the law and the curve
    cmd = ctrl.command(state, u)                               # state: the 18-entry layout
    cmd.rotor_speeds, cmd.thrust, cmd.moments                  # to the motors / a plant

The call runs the same compiled kernel as the simulator
(:func:`~glass_guidance.vehicles.os4_control.os4_controller`), so a plant stepped with
``cmd.actuator`` (for example :func:`~glass_guidance.vehicles.os4_model.os4_plant`) and the
controller's state rates ``cmd.state_rates`` integrated by the caller reproduce
:func:`~glass_guidance.sim.simulate` (tested). The controller's states ``chi``, ``chi_f``,
``xi``, ``rate_f1..3`` live in the state vector (entries 12..17); the caller integrates them
like the others.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.vehicles.base import (
    U_CHI_D,
    U_D,
    U_E,
    U_GAMMA,
    U_LEN,
    U_R1,
    U_RATE,
    U_RATE_NATIVE,
)
from glass_guidance.vehicles.os4_control import AUX_NAMES, CONTROL_AUX_NAMES, os4_controller
from glass_guidance.vehicles.os4_model import N_PLANT_AUX, N_PLANT_STATE, N_STATE

if TYPE_CHECKING:
    from glass_guidance.vehicles.os4 import OS4

__all__ = ["OS4Controller", "OS4Command", "guidance_input"]


def guidance_input(chi_d: float, chi_d_rate: float, e: float, gamma: float, d: float,
                   r1: float = 0.0, rate_native: bool = False) -> NDArray[np.float64]:
    """The guidance input vector ``u`` (:mod:`glass_guidance.vehicles.base` layout).

    Parameters
    ----------
    chi_d, chi_d_rate : float
        Course command [rad] (math frame, CCW from +x) and its rate [rad/s]; for a rate-native
        law the current course and the turn-rate command, with ``rate_native=True``.
    e, gamma, d : float
        Standoff error e = d − r(γ) [m] (positive outside), LOS angle γ [rad], range d [m].
    r1 : float
        Curve slope r'(γ) [m/rad] (0 on a circle).
    """
    u = np.zeros(U_LEN)
    u[U_CHI_D] = chi_d
    u[U_RATE] = chi_d_rate
    u[U_RATE_NATIVE] = 1.0 if rate_native else 0.0
    u[U_E] = e
    u[U_GAMMA] = gamma
    u[U_D] = d
    u[U_R1] = r1
    return u


class OS4Command(NamedTuple):
    """One output of the cascade (plain floats, SI units, radians).

    Attributes
    ----------
    thrust : float
        Commanded collective thrust U1 [N].
    moments : tuple of 3 floats
        Commanded U2, U3 [N] (roll/pitch moment over the arm l) and yaw torque U4 [N m].
    rotor_speeds : tuple of 4 floats
        Commanded rotor speeds Ω1..Ω4 [rad/s] (rotor numbering of
        :mod:`~glass_guidance.vehicles.os4_model`). Improved mode: inside [Ω_min, Ω_max];
        paper mode: the unconstrained allocation (a negative value is the signed √ of Ω² < 0).
    turn_rate : float
        Virtual course rate χ̇ [rad/s].
    rate_limited : bool
        Whether the course-rate limit is active.
    state_rates : tuple of 6 floats
        Derivatives of the controller's states (χ, χ_f, ξ [rad/s], rate_f1..3 [rad/s²]).
    setpoints : dict
        The controller's auxiliary outputs by name (:data:`~glass_guidance.vehicles.
        os4_control.CONTROL_AUX_NAMES`: attitude commands, allocation diagnostics, z − z_d).
    """

    thrust: float
    moments: tuple[float, float, float]
    rotor_speeds: tuple[float, float, float, float]
    turn_rate: float
    rate_limited: bool
    state_rates: tuple[float, ...]
    setpoints: dict[str, float]

    @property
    def actuator(self) -> tuple[float, ...]:
        """The plant's input ``(U1, U2, U3, U4, Ω1..Ω4)`` (:func:`os4_model.os4_plant`)."""
        return (self.thrust, *self.moments, *self.rotor_speeds)


@dataclass(frozen=True)
class OS4Controller:
    """The OS4's course-to-attitude cascade on its own (no law, no plant, no integrator).

    Parameters
    ----------
    vehicle : OS4
        Parameters of the airframe and the cascade (mode, gains, limits).
    """

    vehicle: OS4
    _vp: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_vp", self.vehicle.params())

    def command(self, state: ArrayLike, u: ArrayLike, t: float = 0.0) -> OS4Command:
        """Rotor commands for ``state`` (the 18-entry OS4 layout) and guidance input ``u``.

        Parameters
        ----------
        state : array_like, shape (18,)
            ``[x, y, z, vx, vy, vz, phi, theta, psi, p, q, r, chi, chi_f, xi, rate_f1,
            rate_f2, rate_f3]`` (SI, radians, z up; p, q, r are Euler-angle rates).
        u : array_like, shape (U_LEN,)
            Guidance input, e.g. from :func:`guidance_input`.
        t : float
            Time [s] (the cascade is time-invariant; kept for the kernel signature).
        """
        s = np.ascontiguousarray(state, dtype=float)
        uu = np.ascontiguousarray(u, dtype=float)
        if s.shape != (N_STATE,) or uu.shape != (U_LEN,):
            raise ValueError(f"state must have {N_STATE} entries and u {U_LEN}, got "
                             f"{s.shape} and {uu.shape}")
        sdot = np.zeros(N_STATE)
        aux = np.zeros(len(AUX_NAMES))
        w, flag, act = os4_controller(self._vp, float(t), s, uu, sdot, aux)
        return OS4Command(
            thrust=float(act[0]),
            moments=(float(act[1]), float(act[2]), float(act[3])),
            rotor_speeds=(float(act[4]), float(act[5]), float(act[6]), float(act[7])),
            turn_rate=float(w),
            rate_limited=bool(flag > 0.5),
            state_rates=tuple(float(v) for v in sdot[N_PLANT_STATE:]),
            setpoints={n: float(aux[N_PLANT_AUX + i]) for i, n in enumerate(CONTROL_AUX_NAMES)},
        )
