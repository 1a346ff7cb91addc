"""A checker every vehicle model passes, beside the law checker (``check_law``).

:func:`check_vehicle` exercises a vehicle through its public protocol only
(:mod:`glass_guidance.vehicles.base`: ``state_names``, ``initial_state``, the pose and
right-hand-side kernels — fused, or a controller and a plant composed as the simulator composes
them —, ``turn_rate_limit``, ``default_dt``, ``stiffness_bound`` and the input declarations).
Each named check is reported with its measured value and the limit it is held to:

``state_layout``
    ``state_names`` is non-empty, has no duplicates and starts with ``"x", "y"``.
``initial_state``
    ``initial_state(position, course, command)`` is a finite float vector of that length whose
    first two entries are the start position (for random starts; also for an (x, y, z) start
    when ``position_dim`` is 3).
``initial_pose``
    The pose kernel at the initial state returns the start position and a speed and course that
    agree with the velocity the right-hand side implies there: a vehicle that starts moving
    (the planar models, at their nominal speed) reports that velocity's speed and direction; one
    that starts at rest (the OS4) reports speed 0 and any finite course.
``rhs_finite``
    On random states — initial states at random positions (a few hundred metres), courses and
    commands in [−π, π), with every other entry perturbed by a small relative amount (small
    attitudes and velocities for a quadrotor) — and random guidance inputs ``u`` (course or
    rate-native, course errors up to π, command rates up to 1e6 rad/s, the geometry of a random
    ellipse at that position), the pose, ``sdot``, the auxiliary outputs and the returned turn
    rate are finite and no kernel raises.
``rate_flag``
    The returned flag is 0 or 1 on those states. None of them is lost (they are small
    perturbations of valid starts), so −1 (lost) counts as a failure here.
``turn_rate_limit``
    |returned turn rate| ≤ ``turn_rate_limit()`` (+ 1e-9 relative) on every sample, huge course
    errors and command rates included.
``input_declarations``
    A vehicle that declares ``uses_geometry = False`` gives the same output whatever the
    geometry entries of ``u`` hold (the simulator leaves them stale at inner stages); one whose
    ``reads_command_rate`` is False gives the same output with the command rate zeroed.
``trimmed_orbit``
    GLASS (k_G = 1.6/r, the 6-DOF study's k_G r_d) on a circle of radius
    r = max(10 s · V, 5 V/ω_max) — a trim turn rate of at most a fifth of the limit —, flown in
    both directions from a start on the curve on its commanded course: the run is ``ok`` and
    |e| stays within the tolerance (default 1 % of r) over the last lap, and over the whole run
    for a vehicle that starts moving (one that starts at rest gets one lap, ≈ 10 guidance time
    constants, to settle).
``stiffness_bound``
    ``stiffness_bound()`` bounds the eigenvalue magnitudes of the vehicle's Jacobian ∂ṡ/∂s with
    the law's command held (the geometry the vehicle reads recomputed from its position), at
    the random states and along the orbit; and the closed loop's (the law's command recomputed
    too, as the integrator does) along the orbit stays within the bound plus the law's share:
    its own rate, the eigenvalue V ∂χ_d/∂n of ideal kinematics closed through it
    at the same pose (V k_G for GLASS on the orbit), or, if larger, the spectral radius of its
    part J_closed − J_vehicle of the Jacobian (where the state reaches the law otherwise, e.g.
    through the ground speed in wind). A fast loop k coupled to the law's rate ρ gives modes
    of at most max(k, √(k ρ)) ≤ k + ρ: measured ≤ bound (1 + tol), resp.
    (bound + law's share)(1 + tol). Central differences with steps h and h/8; a state where they
    disagree (a jump or a kink within h: an angle wrapping at ±π, a saturation edge) is
    skipped. Without the orbit the closed loop is taken at the on-curve starts.
``step_stability``
    ``default_dt() · stiffness_bound()`` ≤ :data:`RK4_LHP_RADIUS`, so the default RK4 step damps
    every decaying mode the bound admits (2.785 holds on the negative real axis only; the
    lightly damped attitude modes of a quadrotor are complex).

A failed check never stops the others. ``check_vehicle(..., strict=True)`` or
:meth:`VehicleCheckReport.assert_ok` raises ``AssertionError`` with one line naming each failed
check.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.angles import wrap_angles
from glass_guidance.core.interrupts import raise_if_interrupt
from glass_guidance.vehicles.base import (
    RK4_STABILITY,
    U_CHI_D,
    U_D,
    U_E,
    U_GAMMA,
    U_LEN,
    U_R1,
    U_RATE,
    U_RATE_NATIVE,
    VEHICLES,
    Vehicle,
)

__all__ = ["check_vehicle", "VehicleCheckReport", "VehicleCheck", "CHECK_NAMES",
           "RK4_LHP_RADIUS"]

#: the RK4 stability radius of the left half-plane (one constant, declared with the vehicles)
RK4_LHP_RADIUS = RK4_STABILITY

#: the checks, in the order they are reported
CHECK_NAMES = ("state_layout", "initial_state", "initial_pose", "rhs_finite", "rate_flag",
               "turn_rate_limit", "input_declarations", "trimmed_orbit", "stiffness_bound",
               "step_stability")

_ORBIT_KR = 1.6  # k_G r_d of the GLASS 6-DOF study (k_G = 0.08 1/m on r_d = 20 m)
_ORBIT_BEARING = math.radians(-29.0)
_FD_REL = 1e-6  # central-difference step, relative to max(1, |s_i|)
_ABS_TOL = 1e-6  # [1/s] absolute slack of the stiffness comparisons (difference noise)


@dataclass(frozen=True)
class VehicleCheck:
    """Outcome of one named check of :func:`check_vehicle`.

    Attributes
    ----------
    name : str
        Check name (one of :data:`CHECK_NAMES`).
    passed : bool
        Whether the vehicle passed it.
    value : float
        The measured value (unit in ``message``; NaN when nothing could be measured).
    limit : float
        The limit ``value`` is compared with (NaN for pass/fail checks without one).
    message : str
        One line: what was measured against what.
    """

    name: str
    passed: bool
    value: float
    limit: float
    message: str


@dataclass
class VehicleCheckReport:
    """Outcome of :func:`check_vehicle`.

    Attributes
    ----------
    vehicle : str
        Vehicle name (and class, when it differs from the registered one).
    checks : list of VehicleCheck
        One entry per check that ran, in :data:`CHECK_NAMES` order.
    details : dict
        Further measurements: ``"orbit"`` (radius [m], k_G [1/m], per direction status,
        steady error [m], last-lap and whole-run peak |e| [m]), ``"stiffness"`` (bound and
        spectral radii [1/s]), ``"start"`` (``"moving"`` or ``"at rest"``).
    """

    vehicle: str
    checks: list[VehicleCheck] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when every check that ran passed."""
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> list[str]:
        """One line ``"name: message"`` per failed check (empty: the vehicle passed)."""
        return [f"{c.name}: {c.message}" for c in self.checks if not c.passed]

    def __getitem__(self, name: str) -> VehicleCheck:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no check {name!r} in this report (ran: "
                       f"{', '.join(c.name for c in self.checks)})")

    def failed(self) -> list[str]:
        """Names of the failed checks."""
        return [c.name for c in self.checks if not c.passed]

    def assert_ok(self) -> None:
        """Raise ``AssertionError`` with one line naming every failed check."""
        if not self.ok:
            raise AssertionError(f"vehicle {self.vehicle!r} failed its checks: "
                                 + "; ".join(self.failures))

    def table(self) -> str:
        """The checks as a plain-text table (one line each)."""
        lines = []
        for c in self.checks:
            lines.append(f"{c.name:<19} {'pass' if c.passed else 'FAIL'}  "
                         f"{c.value:>11.4g} {c.limit:>11.4g}  {c.message}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# kernel access


class _Kernels:
    """The vehicle's compiled kernels and packed parameters, callable from Python."""

    def __init__(self, vehicle: Vehicle) -> None:
        from glass_guidance.sim.compose import vehicle_rhs

        cls = type(vehicle)
        self.vp = np.ascontiguousarray(vehicle.params(), dtype=float)
        self.pose_kernel = cls.pose_kernel
        self.rhs_kernel = vehicle_rhs(cls)
        self.ns = len(cls.state_names)
        self.naux = max(1, len(cls.aux_names))

    def pose(self, s: NDArray[np.float64]) -> tuple[float, float, float, float]:
        x, y, chi, spd = self.pose_kernel(self.vp, s)
        return float(x), float(y), float(chi), float(spd)

    def rhs(self, t: float, s: NDArray[np.float64], u: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], float, float, NDArray[np.float64]]:
        sdot = np.zeros(s.size)
        aux = np.zeros(self.naux)
        w, flag = self.rhs_kernel(self.vp, float(t), np.ascontiguousarray(s, dtype=float),
                                  np.ascontiguousarray(u, dtype=float), sdot, aux)
        return sdot, float(w), float(flag), aux


def _geometry(cp: NDArray[np.float64], x: float, y: float) -> tuple[float, float, float, float]:
    """(e, γ, d, r') of (x, y) w.r.t. the packed curve ``cp``."""
    from glass_guidance.geometry.kernels import polar_state

    d, g, e, _r, r1, _r2 = polar_state(cp, x, y)
    return float(e), float(g), float(d), float(r1)


def _guidance_input(law: Any, cp, lp, ideal: bool, pose: tuple[float, float, float, float]
                    ) -> NDArray[np.float64]:
    """The simulator's ``u`` at a pose: the law's command and the standoff geometry."""
    x, y, chi, spd = pose
    chi_d, rate = type(law).kernel(lp, cp, x, y, chi, spd, ideal)
    e, g, d, r1 = _geometry(cp, x, y)
    u = np.empty(U_LEN)
    u[U_CHI_D] = chi_d
    u[U_RATE] = rate
    u[U_RATE_NATIVE] = 1.0 if law.rate_native else 0.0
    u[U_E], u[U_GAMMA], u[U_D], u[U_R1] = e, g, d, r1
    return u


def _jacobian(f: Callable[[NDArray[np.float64]], NDArray[np.float64]], s: NDArray[np.float64],
              rel: float = _FD_REL) -> NDArray[np.float64]:
    """Central-difference Jacobian of ``f`` at ``s`` (step ``rel``·max(1, |s_i|))."""
    n = s.size
    jac = np.empty((n, n))
    for i in range(n):
        h = rel * max(1.0, abs(float(s[i])))
        a = s.copy()
        b = s.copy()
        a[i] += h
        b[i] -= h
        jac[:, i] = (f(a) - f(b)) / (2.0 * h)
    return jac


def _smooth_jacobian(f: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                     s: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """The Jacobian where two difference steps (h, h/8) agree, else None: ``f`` has a jump or
    a kink (a wrap of an angle at ±π, a saturation edge) within h of ``s``."""
    j1 = _jacobian(f, s)
    j2 = _jacobian(f, s, _FD_REL / 8.0)
    if not (np.all(np.isfinite(j1)) and np.all(np.isfinite(j2))):
        return j1
    if np.max(np.abs(j1 - j2)) > 1e-4 * (1.0 + np.max(np.abs(j2))):
        return None
    return j2


def _spectral_radius(jac: NDArray[np.float64]) -> float:
    if not np.all(np.isfinite(jac)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(jac)))) if jac.size else 0.0


# ---------------------------------------------------------------------------------------------
# the checks


class _Runner:
    def __init__(self, rep: VehicleCheckReport) -> None:
        self.rep = rep

    def add(self, name: str, passed: bool, value: float, limit: float, message: str) -> None:
        self.rep.checks.append(VehicleCheck(name, bool(passed), float(value), float(limit),
                                            message))

    def run(self, name: str, fn: Callable[[], tuple[bool, float, float, str]]) -> bool:
        try:
            passed, value, limit, msg = fn()
        except Exception as exc:  # noqa: BLE001 - reported as the check's failure, not raised
            raise_if_interrupt(exc)
            passed, value, limit = False, math.nan, math.nan
            msg = f"raised {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        self.add(name, passed, value, limit, msg)
        return passed


def _check_layout(cls: type[Vehicle]) -> tuple[bool, float, float, str]:
    names = tuple(cls.state_names)
    n = float(len(names))
    if not names:
        return False, n, math.nan, "state_names is empty"
    dup = sorted({s for s in names if names.count(s) > 1})
    if dup:
        return False, n, math.nan, f"state_names repeats {', '.join(map(repr, dup))}"
    if names[:2] != ("x", "y"):
        return False, n, math.nan, f"state_names must start with 'x', 'y', got {names[:2]!r}"
    return True, n, math.nan, f"{len(names)} states {', '.join(names)}"


def _starts(rng: np.random.Generator, n: int, spread: float) -> tuple[NDArray, NDArray, NDArray]:
    pos = rng.uniform(-spread, spread, (n, 2))
    course = rng.uniform(-math.pi, math.pi, n)
    cmd = rng.uniform(-math.pi, math.pi, n)
    return pos, course, cmd


def _check_initial_state(vehicle: Vehicle, rng: np.random.Generator, spread: float
                         ) -> tuple[bool, float, float, str]:
    cls = type(vehicle)
    ns = len(cls.state_names)
    pos, course, cmd = _starts(rng, 8, spread)
    worst = 0.0
    for p, c, m in zip(pos, course, cmd, strict=True):
        starts = [p]
        if cls.position_dim == 3:
            starts.append(np.array([p[0], p[1], 5.0]))
        for q in starts:
            s = vehicle.initial_state(q, float(c), float(m))
            if not isinstance(s, np.ndarray) or s.dtype != np.float64 or s.ndim != 1:
                return (False, math.nan, math.nan,
                        f"initial_state must return a 1-D float64 array, got {type(s).__name__}"
                        f" {getattr(s, 'dtype', '')}")
            if s.size != ns:
                return (False, float(s.size), float(ns),
                        f"initial_state has {s.size} entries, state_names {ns}")
            if not np.all(np.isfinite(s)):
                return (False, math.nan, math.nan,
                        f"initial_state is not finite at position {list(q)}")
            worst = max(worst, float(np.max(np.abs(s[:2] - q[:2]))))
    tol = 1e-9 * spread
    return (worst <= tol, worst, tol,
            f"|(x, y) - start| = {worst:.3g} m (limit {tol:.3g} m) over 8 random starts")


def _check_initial_pose(vehicle: Vehicle, kern: _Kernels, rng: np.random.Generator,
                        spread: float, rep: VehicleCheckReport) -> tuple[bool, float, float, str]:
    from glass_guidance.geometry.curves import Circle

    cp = Circle(radius=spread).params()
    pos, course, _ = _starts(rng, 8, spread)
    worst = 0.0
    moving = []
    speeds = []
    for p, c in zip(pos, course, strict=True):
        s = vehicle.initial_state(p, float(c), float(c))
        x, y, chi, spd = kern.pose(s)
        if not all(math.isfinite(v) for v in (x, y, chi, spd)):
            return False, math.nan, math.nan, f"pose at the start {list(p)} is not finite"
        worst = max(worst, abs(x - p[0]), abs(y - p[1]))
        u = np.zeros(U_LEN)
        u[U_CHI_D] = c
        u[U_E], u[U_GAMMA], u[U_D], u[U_R1] = _geometry(cp, float(p[0]), float(p[1]))
        sdot = kern.rhs(0.0, s, u)[0]
        vx, vy = float(sdot[0]), float(sdot[1])
        v = math.hypot(vx, vy)
        scale = max(1.0, float(vehicle.speed))
        if abs(spd - v) > 1e-9 * scale:
            return (False, abs(spd - v), 1e-9 * scale,
                    f"pose speed {spd:.6g} m/s at the start, the right-hand side moves at "
                    f"{v:.6g} m/s")
        if v > 1e-9 * scale:
            dc = abs(float(wrap_angles(chi - math.atan2(vy, vx))))
            if dc > 1e-9:
                return (False, dc, 1e-9,
                        f"pose course {chi:.6g} rad at the start, the right-hand side moves "
                        f"along {math.atan2(vy, vx):.6g} rad")
            moving.append(True)
        else:
            moving.append(False)
        speeds.append(spd)
    if any(moving) and not all(moving):
        return False, math.nan, math.nan, "some starts move and some are at rest"
    kind = "moving" if moving[0] else "at rest"
    rep.details["start"] = kind
    tol = 1e-9 * spread
    what = (f"moving at {max(speeds):.6g} m/s along the pose course (nominal "
            f"{float(vehicle.speed):.6g} m/s)" if moving[0] else "at rest (speed 0)")
    return (worst <= tol, worst, tol,
            f"pose position error {worst:.3g} m (limit {tol:.3g} m); starts {what}")


class _Sample(NamedTuple):
    t: float  # time [s]
    s: NDArray[np.float64]  # state
    u: NDArray[np.float64]  # guidance input
    cp: NDArray[np.float64]  # packed curve whose geometry u holds


def _random_samples(vehicle: Vehicle, kern: _Kernels, rng: np.random.Generator, n: int,
                    spread: float, perturbation: float) -> list[_Sample]:
    """Perturbed initial states with random guidance inputs (module docstring)."""
    from glass_guidance.geometry.curves import Ellipse

    pos, course, cmd = _starts(rng, n, spread)
    # 0: near trim (course error ~3 mrad, slow command), 1-4: any course error with command
    # rates ~0.5 and ~5 rad/s, ±1e3 and ±1e6 rad/s
    kind = rng.choice(5, n, p=[0.3, 0.2, 0.2, 0.15, 0.15])
    native = rng.uniform(size=n) < 0.25
    out = []
    for i in range(n):
        s = vehicle.initial_state(pos[i], float(course[i]), float(cmd[i]))
        s = np.asarray(s, dtype=float).copy()
        rest = s[2:]
        s[2:] = rest + rng.normal(0.0, 1.0, rest.size) * perturbation * (1.0 + np.abs(rest))
        x, y, chi, _spd = kern.pose(s)
        u = np.zeros(U_LEN)
        k = int(kind[i])
        rate = [rng.normal(0.0, 0.05), rng.normal(0.0, 0.5), rng.normal(0.0, 5.0),
                rng.choice([-1e3, 1e3]), rng.choice([-1e6, 1e6])][k]
        if native[i]:
            u[U_CHI_D] = chi
            u[U_RATE_NATIVE] = 1.0
        elif k == 0:
            u[U_CHI_D] = float(wrap_angles(chi + rng.normal(0.0, 0.003)))
        elif i % 10 == 0:  # the largest course error, at the wrap point
            u[U_CHI_D] = float(wrap_angles(chi + math.pi))
        else:
            u[U_CHI_D] = rng.uniform(-math.pi, math.pi)
        u[U_RATE] = rate
        a, b = rng.uniform(20.0, 300.0, 2)
        c = rng.uniform(-spread, spread, 2)
        if math.hypot(x - c[0], y - c[1]) < 1.0:
            c[0] += 50.0
        cp = Ellipse(a=float(a), b=float(b), center=(float(c[0]), float(c[1])),
                     rotation=float(rng.uniform(-math.pi, math.pi))).params()
        u[U_E], u[U_GAMMA], u[U_D], u[U_R1] = _geometry(cp, x, y)
        out.append(_Sample(float(rng.uniform(0.0, 100.0)), s, u, cp))
    return out


def _check_random(vehicle: Vehicle, kern: _Kernels, samples, run: _Runner) -> list[int]:
    """The finiteness, flag and turn-rate checks; returns the indices of the good samples."""
    limit = float(vehicle.turn_rate_limit())
    bad_finite: list[str] = []
    bad_flag: list[str] = []
    peak = 0.0
    worst_at = ""
    good = []
    for k, (t, s, u, _cp) in enumerate(samples):
        where = (f"sample {k} (x={s[0]:.4g}, y={s[1]:.4g}, chi_d={u[U_CHI_D]:.4g}, "
                 f"rate={u[U_RATE]:.3g}, rate_native={int(u[U_RATE_NATIVE])})")
        try:
            pose = kern.pose(s)
            sdot, w, flag, aux = kern.rhs(t, s, u)
        except Exception as exc:  # noqa: BLE001 - a kernel that raises fails the check
            raise_if_interrupt(exc)
            bad_finite.append(f"raised {type(exc).__name__} at {where}")
            continue
        if not (all(math.isfinite(v) for v in pose) and np.all(np.isfinite(sdot))
                and math.isfinite(w) and np.all(np.isfinite(aux))):
            what = ("sdot" if not np.all(np.isfinite(sdot)) else
                    "turn rate" if not math.isfinite(w) else
                    "pose" if not all(math.isfinite(v) for v in pose) else "aux")
            bad_finite.append(f"non-finite {what} at {where}")
        else:
            good.append(k)
        if flag not in (0.0, 1.0):
            bad_flag.append(f"flag {flag:g} at {where}")
        if math.isfinite(w) and abs(w) > peak:
            peak = abs(w)
            worst_at = where
    n = len(samples)
    run.add("rhs_finite", not bad_finite, float(len(bad_finite)), 0.0,
            f"{len(bad_finite)} of {n} random samples bad" + (f", first: {bad_finite[0]}"
                                                            if bad_finite else ""))
    run.add("rate_flag", not bad_flag, float(len(bad_flag)), 0.0,
            f"{len(bad_flag)} of {n} flags outside {{0, 1}}"
            + (f", first: {bad_flag[0]}" if bad_flag else ""))
    slack = 1e-9 * max(1.0, limit) if math.isfinite(limit) else 0.0
    ok = peak <= limit + slack
    run.add("turn_rate_limit", ok, peak, limit,
            f"peak |turn rate| {peak:.6g} rad/s, limit {limit:.6g} rad/s"
            + ("" if ok else f", at {worst_at}"))
    return good


def _check_declarations(vehicle: Vehicle, kern: _Kernels, samples, rng: np.random.Generator
                        ) -> tuple[bool, float, float, str]:
    cls = type(vehicle)
    tests = []
    if not cls.uses_geometry:
        tests.append("geometry")
    if not cls.reads_command_rate(np.atleast_2d(kern.vp)):
        tests.append("command rate")
    if not tests:
        return True, 0.0, 0.0, "reads the geometry and the command rate (nothing to verify)"
    diff = 0.0
    for t, s, u, _cp in samples:
        ref = kern.rhs(t, s, u)
        for what in tests:
            v = u.copy()
            if what == "geometry":
                v[U_E], v[U_GAMMA], v[U_D], v[U_R1] = rng.uniform(-100.0, 100.0, 4)
                v[U_D] = abs(v[U_D]) + 1.0
            else:
                if u[U_RATE_NATIVE] > 0.5:
                    continue
                v[U_RATE] = 0.0
            alt = kern.rhs(t, s, v)
            d = max(float(np.max(np.abs(alt[0] - ref[0]))), abs(alt[1] - ref[1]),
                    abs(alt[2] - ref[2]))
            if not d <= 0.0:
                return (False, d, 0.0,
                        f"declares it ignores the {what} but its output changes by {d:.3g} "
                        f"when the {what} does (x={s[0]:.4g}, y={s[1]:.4g})")
            diff = max(diff, d)
    return (True, diff, 0.0,
            f"output independent of the {' and the '.join(tests)} on {len(samples)} samples")


def _orbit_setup(vehicle: Vehicle, radius: float | None) -> tuple[float, list, NDArray]:
    """Orbit radius [m], the GLASS laws (CCW, CW) and the start on the curve."""
    from glass_guidance.geometry.curves import Circle
    from glass_guidance.laws.glass import Glass

    v = float(vehicle.speed)
    wmax = float(vehicle.turn_rate_limit())
    r = float(radius) if radius is not None else max(10.0 * v, 5.0 * v / wmax)
    laws = [Glass(curve=Circle(radius=r), k=_ORBIT_KR / r, direction=s) for s in (1, -1)]
    start = np.array([r * math.cos(_ORBIT_BEARING), r * math.sin(_ORBIT_BEARING)])
    return r, laws, start


def _start_states(vehicle: Vehicle, radius: float | None) -> list:
    """(law, state) at the on-curve start on the commanded course, both directions."""
    from glass_guidance.sim.simulate import initial_states

    _r, laws, start = _orbit_setup(vehicle, radius)
    return [(law, initial_states(law, vehicle, start)[0]) for law in laws]


def _orbit(vehicle: Vehicle, radius: float | None, tol: float | None, t_settle: float | None,
           rep: VehicleCheckReport) -> tuple[tuple[bool, float, float, str], list]:
    """Fly GLASS on the trimmed orbit both ways; return the check and (law, state) pairs
    sampled over the last lap."""
    from glass_guidance.sim.simulate import simulate

    v = float(vehicle.speed)
    r, laws, start = _orbit_setup(vehicle, radius)
    eps = 0.01 * r if tol is None else float(tol)
    lap = 2.0 * math.pi * r / v
    settle = lap if t_settle is None else float(t_settle)
    t_final = settle + lap
    at_rest = rep.details.get("start") == "at rest"
    info: dict[str, Any] = {"radius_m": r, "k_G": _ORBIT_KR / r, "t_final_s": t_final,
                            "tolerance_m": eps, "runs": {}}
    rep.details["orbit"] = info
    states = []
    worst = 0.0
    problems = []
    for law in laws:
        res = simulate(law, vehicle, start, t_final=t_final, tube=eps, record=True,
                       record_dt=lap / 200.0, steady_window=lap)
        m = res.metrics.iloc[0]
        run = res.run(0)
        t = np.asarray(run["t"], dtype=float)
        e = np.abs(np.asarray(run["e"], dtype=float))
        last = t >= t_final - lap - 1e-9
        peak_last = float(np.max(e[last])) if np.any(last) else math.inf
        peak_all = float(np.max(e)) if e.size else math.inf
        checked = peak_last if at_rest else max(peak_last, peak_all)
        tag = "ccw" if law.direction == 1 else "cw"
        info["runs"][tag] = {"status": m["status"], "steady_state_error_m":
                             float(m["steady_state_error_m"]), "peak_error_last_lap_m":
                             peak_last, "peak_error_m": peak_all}
        if m["status"] != "ok":
            problems.append(f"{tag}: status {m['status']}")
            worst = math.inf
            continue
        if not checked <= eps:
            problems.append(f"{tag}: |e| reaches {checked:.3g} m")
        worst = max(worst, checked)
        block = np.column_stack([np.asarray(run[f"state_{name}"], dtype=float)
                                 for name in type(vehicle).state_names])
        for j in np.searchsorted(t, t_final - lap + np.arange(4) * lap / 4.0):
            if j < t.size and np.all(np.isfinite(block[j])):
                states.append((law, block[j].copy()))
    span = "over the last lap" if at_rest else "over the whole run"
    msg = (f"GLASS on r = {r:.4g} m, k_G = {_ORBIT_KR / r:.4g} 1/m, both directions: "
           + ("; ".join(problems) if problems else f"max |e| {worst:.3g} m {span}")
           + f" (limit {eps:.3g} m)")
    return (not problems, worst, eps, msg), states


def _declared_bound(vehicle: Vehicle) -> float | str:
    """The declared stiffness bound, or why there is none."""
    try:
        bound = float(vehicle.stiffness_bound())
    except NotImplementedError:
        return "stiffness_bound() is not declared"
    if not bound >= 0.0:
        return f"stiffness_bound() = {bound!r} is not a number >= 0"
    return bound


def _vehicle_loop(kern: _Kernels, t: float, u: NDArray[np.float64], cp: NDArray[np.float64]
                  ) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """ṡ(s) with the law's command (u[0:3]) held and the geometry recomputed from the position
    (the vehicle's own feedback: the standoff error it may read is a function of its state)."""

    def f(q: NDArray[np.float64]) -> NDArray[np.float64]:
        v = u.copy()
        x, y, _chi, _spd = kern.pose(q)
        v[U_E], v[U_GAMMA], v[U_D], v[U_R1] = _geometry(cp, x, y)
        return kern.rhs(t, q, v)[0]

    return f


def _closed_loop(kern: _Kernels, law: Any, ideal: bool
                 ) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """ṡ(s) with the law's command and the geometry recomputed, as the integrator does."""
    cp = law.curve.params()
    lp = law.params()

    def f(q: NDArray[np.float64]) -> NDArray[np.float64]:
        return kern.rhs(0.0, q, _guidance_input(law, cp, lp, ideal, kern.pose(q)))[0]

    return f


def _check_stiffness(vehicle: Vehicle, kern: _Kernels, samples: list[_Sample], orbit_states,
                     tol: float, rep: VehicleCheckReport) -> tuple[bool, float, float, str]:
    bound = _declared_bound(vehicle)
    if isinstance(bound, str):
        return False, math.nan, math.nan, bound
    info: dict[str, Any] = {"bound_1_s": bound}
    rep.details["stiffness"] = info
    cls = type(vehicle)
    skipped = 0
    own = []  # ρ of the vehicle's Jacobian (command held) at random and orbit states
    for smp in samples:
        jac = _smooth_jacobian(_vehicle_loop(kern, smp.t, smp.u, smp.cp), smp.s)
        if jac is None:
            skipped += 1
        else:
            own.append(_spectral_radius(jac))
    closed = []  # (ρ of the closed loop, ρ of the law's part J_closed - J_vehicle)
    for law, s in orbit_states:
        ideal = bool(cls.ideal_course and not law.rate_native)
        cp = law.curve.params()
        u = _guidance_input(law, cp, law.params(), ideal, kern.pose(s))
        j_own = _smooth_jacobian(_vehicle_loop(kern, 0.0, u, cp), s)
        j_cl = _smooth_jacobian(_closed_loop(kern, law, ideal), s)
        if j_own is None or j_cl is None:
            skipped += 1
            continue
        own.append(_spectral_radius(j_own))
        # the law's share: its own rate on ideal kinematics, or the spectral radius of its part
        # of the Jacobian where the state reaches it otherwise (e.g. the ground speed in wind)
        share = max(_guidance_rate(law, cp, law.params(), kern.pose(s)),
                    _spectral_radius(j_cl - j_own))
        closed.append((_spectral_radius(j_cl), share))
    info["not_differentiable"] = skipped
    if not own:
        return False, math.nan, bound, "no state where the right-hand side is differentiable"
    rho = max(own)
    info["vehicle_max_1_s"] = rho
    info["closed_loop_1_s"] = [c for c, _ in closed]
    info["law_share_1_s"] = [g for _, g in closed]
    slack = 1.0 + tol
    fails = []
    if not rho <= bound * slack + _ABS_TOL:
        fails.append(f"spectral radius {rho:.4g} 1/s with the command held > {bound * slack:.4g}")
    bad = [(c, (bound + g) * slack) for c, g in closed if not c <= (bound + g) * slack + _ABS_TOL]
    if bad:
        c, lim = max(bad, key=lambda p: p[0] - p[1])
        fails.append(f"closed-loop spectral radius {c:.4g} 1/s > (bound + the law's share) x "
                     f"{slack:g} = {lim:.4g}")
    parts = [f"{rho:.4g} 1/s with the command held ({len(own)} states)"]
    if closed:
        parts.append(f"{max(c for c, _ in closed):.4g} 1/s in closed loop ({len(closed)} orbit "
                     f"states; the law's share {max(g for _, g in closed):.3g} 1/s)")
    else:
        parts.append("closed loop not measured")
    if skipped:
        parts.append(f"{skipped} non-differentiable states skipped")
    if fails:
        return False, rho, bound, "; ".join(fails) + f" (declared bound {bound:.4g} 1/s)"
    return True, rho, bound, f"within the declared {bound:.4g} 1/s: " + ", ".join(parts)


def _guidance_rate(law: Any, cp, lp, pose: tuple[float, float, float, float]) -> float:
    """|V ∂χ_d/∂n| [1/s]: the eigenvalue of ideal kinematics closed through ``law`` at ``pose``
    (n: the left normal of the commanded course; V k_G sech(k_G e) for GLASS on a circle)."""
    x, y, chi, spd = pose
    kernel = type(law).kernel
    chi_d, _ = kernel(lp, cp, x, y, chi, spd, True)
    nx, ny = -math.sin(chi_d), math.cos(chi_d)
    h = _FD_REL * max(1.0, abs(x), abs(y))
    a, _ = kernel(lp, cp, x + h * nx, y + h * ny, chi, spd, True)
    b, _ = kernel(lp, cp, x - h * nx, y - h * ny, chi, spd, True)
    return abs(spd * float(wrap_angles(a - b)) / (2.0 * h))


def _check_step(vehicle: Vehicle, rep: VehicleCheckReport) -> tuple[bool, float, float, str]:
    bound = _declared_bound(vehicle)
    if isinstance(bound, str):
        return False, math.nan, RK4_LHP_RADIUS, bound
    dt = float(vehicle.default_dt())
    prod = dt * bound
    measured = rep.details.get("stiffness", {})
    rho = max([measured.get("vehicle_max_1_s", 0.0), *measured.get("closed_loop_1_s", [])])
    ok = prod <= RK4_LHP_RADIUS
    return (ok, prod, RK4_LHP_RADIUS,
            f"default_dt {dt:.4g} s x bound {bound:.4g} 1/s = {prod:.3g} "
            f"({'<=' if ok else '>'} {RK4_LHP_RADIUS} for RK4; measured dt x rho = "
            f"{dt * rho:.3g})")


def check_vehicle(
    vehicle: Vehicle,
    *,
    seed: int = 0,
    n_random: int = 200,
    n_jacobian: int = 20,
    perturbation: float = 0.1,
    spread: float = 300.0,
    orbit: bool = True,
    radius: float | None = None,
    orbit_tol: float | None = None,
    t_settle: float | None = None,
    stiffness_tol: float = 0.05,
    strict: bool = False,
) -> VehicleCheckReport:
    """Check that ``vehicle`` honours the vehicle protocol (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle to check, as configured (a compiled vehicle: not ``external``).
    seed : int
        Seed of the random starts, states and guidance inputs.
    n_random : int
        Number of random (state, input) samples of the right-hand-side checks.
    n_jacobian : int
        How many of them also get a finite-difference Jacobian (stiffness check).
    perturbation : float
        Relative size of the perturbation of the non-position state entries: each gets
        N(0, 1)·perturbation·(1 + |entry|) added to its initial value.
    spread : float
        Random start positions and ellipse centres lie in [−spread, spread]² [m].
    orbit : bool
        Fly the trimmed orbit (``trimmed_orbit``; the closed-loop Jacobians are taken along it).
        Without it (no simulator run, for quick checks), or when the run did not end ``ok``,
        the closed-loop Jacobians are taken at the on-curve starts.
    radius : float, optional
        Orbit radius [m]; default max(10 s · V, 5 V/ω_max).
    orbit_tol : float, optional
        Largest |e| [m] allowed on the orbit; default 1 % of the radius.
    t_settle : float, optional
        Time [s] flown before the last (checked) lap; default one lap.
    stiffness_tol : float
        Relative tolerance of the stiffness comparisons.
    strict : bool
        Raise ``AssertionError`` (one line naming the failed checks) if any check fails.

    Returns
    -------
    VehicleCheckReport

    Raises
    ------
    ValueError
        For a vehicle flown by an external simulator (``external = True``).
    """
    cls = type(vehicle)
    if getattr(cls, "external", False):
        raise ValueError(f"vehicle {cls.name!r} is flown by an external simulator "
                         "(external = True); check_vehicle checks compiled vehicles")
    registered = cls.name in VEHICLES and VEHICLES[cls.name] is cls
    rep = VehicleCheckReport(cls.name if registered else f"{cls.name} ({cls.__name__})")
    run = _Runner(rep)
    rng = np.random.default_rng(seed)
    layout_ok = run.run("state_layout", lambda: _check_layout(cls))
    init_ok = run.run("initial_state", lambda: _check_initial_state(vehicle, rng, spread))
    if not (layout_ok and init_ok):
        return _finish(rep, strict)
    kern = _Kernels(vehicle)
    run.run("initial_pose", lambda: _check_initial_pose(vehicle, kern, rng, spread, rep))
    samples = _random_samples(vehicle, kern, rng, n_random, spread, perturbation)
    samples = [samples[k] for k in _check_random(vehicle, kern, samples, run)]
    run.run("input_declarations", lambda: _check_declarations(vehicle, kern, samples, rng))
    rhs_ok = rep["rhs_finite"].passed
    orbit_states: list = []
    if orbit and rhs_ok:
        holder: dict[str, Any] = {}

        def fly():
            check, holder["states"] = _orbit(vehicle, radius, orbit_tol, t_settle, rep)
            return check

        run.run("trimmed_orbit", fly)
        orbit_states = holder.get("states", [])
    elif orbit:
        run.add("trimmed_orbit", False, math.nan, math.nan,
                "not flown: the right-hand side is not finite on random states")
    if not orbit_states and rhs_ok:
        try:
            orbit_states = _start_states(vehicle, radius)
        except Exception as exc:  # noqa: BLE001 - no closed-loop states; open loop still checked
            raise_if_interrupt(exc)
            orbit_states = []
    run.run("stiffness_bound", lambda: _check_stiffness(vehicle, kern, samples[:n_jacobian],
                                                        orbit_states, stiffness_tol, rep))
    run.run("step_stability", lambda: _check_step(vehicle, rep))
    return _finish(rep, strict)


def _finish(rep: VehicleCheckReport, strict: bool) -> VehicleCheckReport:
    if strict:
        rep.assert_ok()
    return rep
