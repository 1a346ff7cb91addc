"""The guidance-law protocol every law implements, and its shared evaluation helper.

A law maps the vehicle's planar relative state to a command. Two kinds exist:

* **course laws** (``rate_native = False``) return a commanded course χ_d [rad] and its
  analytic rate χ̇_d [rad/s] along the vehicle's *actual* velocity;
* **rate laws** (``rate_native = True``, e.g. autopilot loiter controllers that produce a
  lateral acceleration) return the vehicle's current course and a commanded turn rate
  ω_cmd = a_lat / V [rad/s].

Each law owns a compiled scalar kernel with the signature::

    kernel(lp, cp, x, y, chi, speed, ideal) -> (chi_d, rate)

``lp`` are the law's packed parameters, ``cp`` the packed curve
(:mod:`glass_guidance.geometry.kernels`), ``(x, y)`` the vehicle position [m] in the math frame,
``chi`` its course [rad, CCW from +x], ``speed`` its ground speed [m/s]. With ``ideal=True`` the
rate is evaluated along the commanded course itself (ideal kinematics, χ = χ_d). A law returns
NaN where it is undefined (e.g. the arcsine law beyond its feasibility bound) in ``chi_d`` (and
``rate``); the simulator turns that into a run status, never a NaN that travels. Inner
Runge–Kutta stages check the rate only where the vehicle reads it, so the NaN must be in
``chi_d``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.checks import check_numbers
from glass_guidance.core.plugin import Registry, check_params, param_fields
from glass_guidance.core.specialise import specialise
from glass_guidance.geometry.curves import CURVES, Curve
from glass_guidance.geometry.kernels import polar_rates
from glass_guidance.laws.dispatch import command_index, law_dispatch, law_table

__all__ = ["GuidanceLaw", "LoiterLaw", "LawCommand", "LAWS", "evaluate_kernel",
           "look_angle_command"]


@nb.njit(cache=True)
def look_angle_command(s, lam, dlam, g, d, chi, speed, ideal):
    """Course command ``χ_d = γ + s λ`` and its rate for a radial look-angle law λ(d).

    ``dlam`` is dλ/dd [rad/m]; the rate ``γ̇ + s λ'(d) ḋ`` is evaluated along the actual course
    ``chi`` (or along χ_d itself when ``ideal``).
    """
    chi_d = g + s * lam
    if ideal:
        chi = chi_d
    ddot, gdot = polar_rates(chi, g, d, speed)
    return wrap_angle(chi_d), gdot + s * dlam * ddot


_EVALUATE = Path(__file__).with_name("evaluate_template.py")


@functools.cache
def _evaluator(kernel: Any) -> tuple[Any, int]:
    # the compiled loop and the law's index in it: one loop for every built-in law, on the
    # simulator's table (its compiled dispatch shared with the integrators), or one for a
    # plug-in law alone (a table of one)
    table = law_table(LAWS, stateful=True)
    index = command_index(LAWS, table, kernel)
    if index < 0:
        table, index = ((kernel, False),), 0
    return specialise(_EVALUATE, {"LAW_ID": law_dispatch(table)})["evaluate"], index


def evaluate_kernel(kernel: Any, lp: NDArray[np.float64], cp: NDArray[np.float64],
                    x: NDArray[np.float64], y: NDArray[np.float64], chi: NDArray[np.float64],
                    speed: NDArray[np.float64], ideal: bool
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Evaluate a scalar law kernel over flat arrays (one compiled loop, cached per machine).

    Returns the commanded course χ_d [rad] and its rate [rad/s] at every point; ``ideal``
    evaluates the rate along the commanded course itself. A built-in law is evaluated on the
    simulator's table of laws (a law with memory through its ``stateful_kernel`` at the state
    of a reset, which commands what ``kernel`` does); any other kernel by a loop of its own.
    """
    evaluate, index = _evaluator(getattr(kernel, "__func__", kernel))
    return evaluate(index, lp, cp, x, y, chi, speed, ideal)


@dataclass(frozen=True)
class LawCommand:
    """Output of a law evaluated on arrays of states.

    Attributes
    ----------
    course : ndarray
        Commanded course χ_d [rad] in [-π, π) (rate laws: the current course).
    course_rate : ndarray
        χ̇_d [rad/s] along the actual velocity (rate laws: commanded turn rate).
    """

    course: NDArray[np.float64]
    course_rate: NDArray[np.float64]


@dataclass(frozen=True)
class GuidanceLaw:
    """Base class of guidance laws; subclasses set ``kernel`` and :meth:`params`.

    Parameters are dataclass fields declared with :func:`glass_guidance.core.plugin.param`
    (unit, range); the scenario schema, sweeps and the checks on construction derive from them.
    What gain selection needs is declared here too: ``gain_field`` (the primary gain that
    tuning and matching change), ``gain_sign`` (+1, or −1 for a gain that converges when
    negative), ``gain_bounds`` (search range of |gain|), :meth:`near_orbit_rate` and
    :meth:`gain_for_rate`.

    Attributes
    ----------
    curve : Curve
        The standoff curve the law steers onto.
    direction : int
        Orbit direction s: +1 counter-clockwise (CCW), −1 clockwise (CW).
    """

    curve: Curve
    direction: int = 1

    name: ClassVar[str] = "law"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = None
    #: optional kernel with one scalar of memory, ``(lp, cp, x, y, chi, speed, ideal, state)
    #: -> (chi_d, rate, new_state)``; the state starts at 0.0 and is committed once per control
    #: cycle (a simulator step end), e.g. ArduPilot L1's anti-indecision latch. With the state
    #: of a reset (0.0) it must return exactly the ``(chi_d, rate)`` of ``kernel``: a built-in
    #: law's command is evaluated through it (:func:`~glass_guidance.laws.dispatch.command_index`)
    stateful_kernel: ClassVar[Any] = None
    #: names of the entries of :meth:`params` (the kernel's ``lp``), in order
    packed_layout: ClassVar[tuple[str, ...]] = ()
    #: the law is defined on circles only
    circle_only: ClassVar[bool] = False
    #: primary gain (a parameter field), its admissible sign and search range of |gain|
    gain_field: ClassVar[str] = ""
    gain_sign: ClassVar[int] = 1
    gain_bounds: ClassVar[tuple[float, float]] = (1e-3, 1.0)
    #: the model whose closed-form tube-entry time :meth:`closed_form_tube_time` gives
    #: (``None``: the law has none)
    closed_form_model: ClassVar[str | None] = None

    def __post_init__(self) -> None:
        if not isinstance(self.curve, Curve):
            raise TypeError(f"curve must be a Curve (e.g. Circle(radius=...)), got {self.curve!r}")
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise ValueError(f"direction must be +1 (ccw) or -1 (cw), got {self.direction!r}")
        if self.circle_only and self.curve.name != "circle":
            raise ValueError(f"the {self.name} law is defined for circles only "
                             "(curve.type = 'circle')")
        check_params(self)

    @classmethod
    def supported_curves(cls) -> tuple[str, ...]:
        """Curve types (registered names) the law is defined on."""
        return ("circle",) if cls.circle_only else tuple(CURVES.names())

    def near_orbit_rate(self, speed: float) -> float:
        """Near-orbit linear convergence rate ρ [1/s] of the standoff error at speed V [m/s].

        The decay rate of the slowest mode of e linearised about the orbit under ideal
        kinematics; "matched" comparisons give every law the same ρ.
        """
        raise NotImplementedError(f"{self.name}: no near-orbit rate declared")

    @classmethod
    def gain_for_rate(cls, rate: float, curve: Curve, speed: float,
                      params: dict[str, Any]) -> float:
        """Primary gain that gives near-orbit rate ``rate`` [1/s] (inverse of
        :meth:`near_orbit_rate`); ``params`` are the law's other parameters."""
        raise NotImplementedError(f"{cls.name}: no near-orbit rate declared")

    def closed_form_tube_time_bounds(self, speed: float, e0: ArrayLike, tube: float
                                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Closed-form bounds (lower, upper) [s] on the tube-entry time where only bounds are
        known (GLASS in a corrected wind); None where the law has none."""
        return None

    def closed_form_tube_time(self, speed: ArrayLike, e0: ArrayLike, d0: ArrayLike,
                              tube: ArrayLike) -> NDArray[np.float64]:
        """Closed-form tube-entry time [s] of the model :attr:`closed_form_model` (ideal
        kinematics at constant speed ``speed`` [m/s] from initial error ``e0`` and range ``d0``
        [m], tube ``tube`` [m]); NaN where the law has none. Arrays broadcast."""
        return np.full(np.broadcast(speed, e0, d0, tube).shape, np.nan)

    def params(self) -> NDArray[np.float64]:
        """Packed law parameters passed to the compiled kernel."""
        raise NotImplementedError

    def command(
        self, x: ArrayLike, y: ArrayLike, course: ArrayLike | None = None, speed: ArrayLike = 1.0
    ) -> LawCommand:
        """Evaluate the law on arrays of positions (arrays broadcast).

        Parameters
        ----------
        x, y : array_like
            Vehicle position [m], math frame.
        course : array_like, optional
            Actual course χ [rad]; ``None`` evaluates the rate along the commanded course
            (ideal kinematics).
        speed : array_like
            Ground speed V [m/s] used for the rate, > 0.

        Returns
        -------
        LawCommand
            NaN course and rate where the law is undefined: at the curve centre (see
            :meth:`Curve.at_centre`, where the LOS angle is undefined), where an input is NaN
            and where the law itself is (e.g. the arcsine law beyond its feasibility bound).

        Raises
        ------
        TypeError, ValueError
            An argument is not numbers, is infinite, a speed is not > 0, or the shapes do not
            broadcast (the message names the argument).
        """
        x = check_numbers("x", x, allow_nan=True)
        y = check_numbers("y", y, allow_nan=True)
        ideal = course is None
        chi = np.zeros(()) if ideal else check_numbers("course", course, allow_nan=True)
        vs = check_numbers("speed", speed, gt=0.0, allow_nan=True)
        try:
            shape = np.broadcast_shapes(x.shape, y.shape, vs.shape, chi.shape)
        except ValueError:
            raise ValueError(f"x, y, course, speed: shapes {x.shape}, {y.shape}, "
                             f"{'None' if ideal else chi.shape}, {vs.shape} do not broadcast"
                             ) from None
        xs, ys, cs, vs = (np.array(np.broadcast_to(a, shape), dtype=float).ravel()
                          for a in (x, y, chi, vs))
        # undefined points get NaN, evaluated at a harmless point instead (no division by 0)
        undefined = ~(np.isfinite(xs) & np.isfinite(ys) & np.isfinite(cs) & np.isfinite(vs))
        undefined |= self.curve.at_centre(np.where(undefined, np.inf, xs), ys)
        if np.any(undefined):
            cp = self.curve.params()
            xs[undefined] = cp[1] + 2.0 * max(cp[4], cp[5])
            ys[undefined] = cp[2]
            cs[undefined] = 0.0
            vs[undefined] = 1.0
        cd, rt = evaluate_kernel(self.kernel, self.params(), self.curve.params(), xs, ys,
                                 cs, vs, ideal)
        cd[undefined] = np.nan
        rt[undefined] = np.nan
        return LawCommand(cd.reshape(shape), rt.reshape(shape))

    def wind_slots(self) -> tuple[int, int] | None:
        """Indices in :meth:`params` of the steady wind (w_x, w_y) [m/s, math frame] the kernel
        works in: the entries named ``"w_x"`` and ``"w_y"`` in :attr:`packed_layout`. ``None``:
        the law takes no wind (no such entries, or a ``wind_correction`` field set False).
        :class:`~glass_guidance.online.Guidance` writes a given or estimated wind there."""
        layout = self.packed_layout
        if "w_x" not in layout or "w_y" not in layout or not getattr(self, "wind_correction",
                                                                     True):
            return None
        return layout.index("w_x"), layout.index("w_y")

    def initial_course(self, x: float, y: float, speed: float = 1.0) -> float:
        """Course [rad] a vehicle starting at (x, y) takes by default: the commanded course."""
        return float(self.command(x, y, None, speed).course)

    def describe(self) -> dict[str, Any]:
        """Parameters of the law as a plain dict (for summaries and reports).

        Name, direction and every declared parameter of the law (gains and flags as scalars,
        vectors such as a wind as lists).
        """
        out: dict[str, Any] = {"law": self.name,
                               "direction": "ccw" if self.direction == 1 else "cw"}
        for pf in param_fields(type(self)):
            v = getattr(self, pf.name)
            out[pf.name] = (v if v is None or isinstance(v, bool | str) else
                            [float(a) for a in v] if isinstance(v, tuple) else float(v))
        return out


def circle_radius(curve: Curve) -> float:
    """Radius r_d [m] of a circle (``ValueError`` for other curves: near-orbit rate matching
    of the circle-only laws needs it)."""
    if curve.name != "circle":
        raise ValueError("near-orbit rate matching of this law needs a circle")
    return float(curve.radius)  # type: ignore[attr-defined]


def second_order_rate(period: float, damping: float) -> float:
    """Slowest-mode decay rate [1/s] of s² + 2ζω s + ω² with ω = 2π/T: ζω for ζ ≤ 1, else
    ω(ζ − √(ζ² − 1))."""
    omega = 2.0 * math.pi / float(period)
    z = float(damping)
    return omega * (z if z <= 1.0 else z - math.sqrt(z * z - 1.0))


@dataclass(frozen=True)
class LoiterLaw(GuidanceLaw):
    """Base of the autopilot loiter laws tuned by a period T [s] and a damping ratio ζ.

    Subclasses declare the fields ``period`` and ``damping``. Near the orbit their error obeys
    ë + 4πζ/T ė + (2π/T)² e = 0; the primary gain is the period.
    """

    rate_native: ClassVar[bool] = True
    circle_only: ClassVar[bool] = True
    packed_layout: ClassVar[tuple[str, ...]] = ("period", "damping", "s")
    gain_field: ClassVar[str] = "period"
    gain_bounds: ClassVar[tuple[float, float]] = (1.0, 300.0)

    def near_orbit_rate(self, speed: float) -> float:
        """Slowest-mode decay rate of ë + 4πζ/T ė + (2π/T)² e = 0 [1/s]."""
        return second_order_rate(self.period, self.damping)  # type: ignore[attr-defined]

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):  # noqa: D102
        default = {f.name: f.default for f in dataclasses.fields(cls)}["damping"]
        return second_order_rate(1.0, params.get("damping", default)) / float(rate)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.period), float(self.damping),  # type: ignore[attr-defined]
                         float(self.direction)])


#: guidance laws by name (``[guidance] law = ...``); a law registers with its decorator
LAWS: Registry[GuidanceLaw] = Registry("law")
