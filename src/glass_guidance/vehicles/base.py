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
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.plugin import Registry, param_fields

__all__ = ["Vehicle", "VEHICLES", "AuxMetric", "U_CHI_D", "U_RATE", "U_RATE_NATIVE", "U_E",
           "U_GAMMA", "U_D", "U_R1", "U_LEN"]

U_CHI_D, U_RATE, U_RATE_NATIVE, U_E, U_GAMMA, U_D, U_R1 = range(7)
U_LEN = 7


@dataclass(frozen=True)
class AuxMetric:
    """A named per-run metric a vehicle derives from its auxiliary outputs (``aux_names``).

    The simulator stores it as a column ``name`` of :attr:`SimResult.metrics`.

    Attributes
    ----------
    name : str
        Column name, with its unit as suffix (``peak_tilt_deg``).
    channels : tuple of str
        Auxiliary outputs it reads. Several combine as max of maxima (``"max"``), min of minima
        (``"min"``) or mean of means (``"mean"``, ``"steady_abs_mean"``).
    stat : {"max", "min", "mean", "steady_abs_mean"}
        Over all samples (step ends) of the run; ``"steady_abs_mean"``: mean of |value| over
        the run's steady window (the last ``steady_window`` seconds).
    scale : float
        Factor applied to the statistic (e.g. 180/π for degrees).
    unit : str
        Unit of the scaled value.
    """

    name: str
    channels: tuple[str, ...]
    stat: Literal["max", "min", "mean", "steady_abs_mean"]
    scale: float = 1.0
    unit: str = ""


#: |h λ| within which classical RK4 is stable for every eigenvalue λ of the left half-plane
#: (the smallest radius of its stability region there, reached near 123°; 2.785 holds only on
#: the negative real axis)
RK4_STABILITY = 2.6155

#: vehicle models by name (``[vehicle] model = ...``); a vehicle registers with its decorator
VEHICLES: Registry[Vehicle] = Registry("vehicle model")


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
    #: or, instead of ``rhs_kernel``, a controller and a plant kernel the simulator composes
    #: (:mod:`glass_guidance.sim.compose`): ``controller(vp, t, s, u, sdot, aux) ->
    #: (turn_rate, flag, act)`` and ``plant(vp, t, s, act, sdot, aux) -> lost``
    controller_kernel: ClassVar[Any] = None
    plant_kernel: ClassVar[Any] = None
    state_names: ClassVar[tuple[str, ...]] = ()
    #: names of the entries of :meth:`params` (the kernels' ``vp``), in order
    packed_layout: ClassVar[tuple[str, ...]] = ()
    aux_names: ClassVar[tuple[str, ...]] = ()
    #: per-run metrics derived from the auxiliary outputs (columns of ``SimResult.metrics``)
    aux_metrics: ClassVar[tuple[AuxMetric, ...]] = ()
    #: dimension of a start position: [x, y] or [x, y, z]
    position_dim: ClassVar[int] = 2
    #: True for vehicles flown by an external simulator (not the compiled integrator)
    external: ClassVar[bool] = False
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
        feed-forward) returns False, and the simulator's inner Runge–Kutta stages then pass it
        0 and check only the command for NaN (rate-native laws always pass it).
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

    def stiffness_bound(self) -> float:
        """Upper bound [1/s] on |λ| over the eigenvalues λ of the right-hand side's Jacobian.

        The Jacobian ∂ṡ/∂s of ``rhs`` with the law's command ``u[0:3]`` held and the geometry
        ``u[3:7]`` recomputed from the position (the vehicle's own loops, its use of the
        standoff error included); closing the loop through a law adds the law's own, slow,
        rate. The default step must respect it: ``default_dt() * stiffness_bound()`` at most
        2.6 (the smallest radius of RK4's stability region in the left half-plane; the
        interval 2.785 on the negative real axis does not cover the complex, lightly damped
        modes of attitude loops). Every compiled vehicle declares it
        (:func:`glass_guidance.analysis.vehicle_check.check_vehicle` verifies it); the default
        raises ``NotImplementedError``.
        """
        raise NotImplementedError(f"{self.name}: no stiffness bound declared")

    def check_step(self, dt: float) -> None:
        """Reject an RK4 step ``dt`` [s] past the stability bound of this vehicle's dynamics.

        Raises ``ValueError`` naming ``run.dt`` and the largest stable step when
        ``dt * stiffness_bound()`` exceeds :data:`RK4_STABILITY` (the stability interval of
        classical RK4 on the negative real axis): such a run would oscillate or blow up while
        looking finished.
        """
        stiff = self.stiffness_bound()
        if stiff > 0.0 and dt * stiff > RK4_STABILITY:
            raise ValueError(
                f"run.dt: step {dt:g} s is beyond the stability bound of the {self.name} "
                f"vehicle (its fastest rate {stiff:g} 1/s needs dt <= {RK4_STABILITY / stiff:.3g} "
                "s for RK4)")

    def summary_labels(self) -> dict[str, Any]:
        """Settings in effect that a run summary repeats at its top level (default none)."""
        return {}

    def describe(self) -> dict[str, Any]:
        """Parameters as a plain dict: the model name and every declared parameter."""
        out: dict[str, Any] = {"model": self.name}
        for pf in param_fields(type(self)):
            v = getattr(self, pf.name)
            out[pf.name] = list(v) if isinstance(v, tuple) else v
        return out
