"""A checker every guidance law passes (in the spirit of Gymnasium's ``check_env``).

:func:`check_law` exercises a law through its public protocol only:

1. **finite outputs** — on random states (range 0.05–3 × the curve size, any bearing and
   course, speeds 1–40 m/s) the kernel returns finite (χ_d, rate), except where the law declares
   itself undefined through ``check_feasible(x, y)`` (then both outputs must be NaN);
2. **course range** — χ_d lies in [−π, π);
3. **both directions** — the law can be built with direction +1 and −1 and they differ;
4. **mirror symmetry** — reflecting the state about the curve's own x axis and flipping the
   direction reflects the command: χ_d → 2θ − χ_d, rate → −rate (θ = curve rotation);
5. **convergence** — under ideal kinematics from an inside and an outside start, in both
   directions, the run is ``ok``, enters the tube, ends inside it, and circulates in the
   commanded direction.

Problems are collected in a :class:`LawCheckReport`; ``check_law(..., strict=True)`` raises
``AssertionError`` listing them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from glass_guidance.core.angles import wrap_angles
from glass_guidance.core.interrupts import raise_if_interrupt
from glass_guidance.laws.base import GuidanceLaw

__all__ = ["check_law", "LawCheckReport"]


@dataclass
class LawCheckReport:
    """Outcome of :func:`check_law`.

    Attributes
    ----------
    law : str
        Law name.
    failures : list of str
        One line per failed check (empty: the law passed).
    convergence : list of dict
        Per convergence run: direction, start, status, tube entry time [s], final error [m].
    """

    law: str
    failures: list[str] = field(default_factory=list)
    convergence: list[dict] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every check passed."""
        return not self.failures


def _size(law: GuidanceLaw) -> float:
    pts = law.curve.points(181) - np.asarray(law.curve.center)
    return float(np.mean(np.hypot(pts[:, 0], pts[:, 1])))


def _defined(law: GuidanceLaw, x: float, y: float) -> bool:
    check = getattr(law, "check_feasible", None)
    if check is None:
        return True
    try:
        check(x, y)
    except ValueError:
        return False
    return True


def _mirror(law: GuidanceLaw, x, y, chi):
    cx, cy = law.curve.center
    th = law.curve.rotation
    c2, s2 = math.cos(2 * th), math.sin(2 * th)
    px, py = x - cx, y - cy
    return cx + c2 * px + s2 * py, cy + s2 * px - c2 * py, wrap_angles(2 * th - chi)


def check_law(
    law: GuidanceLaw,
    *,
    speed: float = 20.0,
    n_random: int = 200,
    seed: int = 0,
    convergence: bool = True,
    inside: float = 0.6,
    outside: float = 2.5,
    t_final: float | None = None,
    tube: float | None = None,
    strict: bool = False,
) -> LawCheckReport:
    """Check that ``law`` honours the guidance-law protocol (see module docstring).

    Parameters
    ----------
    law : GuidanceLaw
        The law to check (its curve, gain and direction are used as given).
    speed : float
        Ground speed V [m/s] of the convergence runs.
    n_random : int
        Number of random states for the output checks.
    seed : int
        Seed of the random states.
    convergence : bool
        Also run the ideal-kinematics convergence checks.
    inside, outside : float
        Start ranges of the convergence runs as fractions of the curve's mean radius.
    t_final : float, optional
        Simulated time [s]; default 3 r/V + 25/ρ (ρ: near-orbit rate if registered, else V/r).
    tube : float, optional
        Tube half-width [m]; default 0.5 % of the mean radius.
    strict : bool
        Raise ``AssertionError`` if any check fails.
    """
    from glass_guidance.sim.simulate import simulate
    from glass_guidance.vehicles.planar import Kinematic

    rep = LawCheckReport(law.name)
    rng = np.random.default_rng(seed)
    size = _size(law)
    cx, cy = law.curve.center
    rho = size * rng.uniform(0.05, 3.0, n_random)
    bearing = rng.uniform(-math.pi, math.pi, n_random)
    x = cx + rho * np.cos(bearing)
    y = cy + rho * np.sin(bearing)
    chi = rng.uniform(-math.pi, math.pi, n_random)
    v = rng.uniform(1.0, 40.0, n_random)
    laws = {}
    for s in (1, -1):
        try:
            laws[s] = dataclasses.replace(law, direction=s)
        except Exception as exc:  # noqa: BLE001 - reported, not raised
            raise_if_interrupt(exc)
            rep.failures.append(f"direction {s}: cannot build the law ({exc})")
    if len(laws) < 2:
        return _finish(rep, strict)
    defined = np.array([_defined(law, xi, yi) for xi, yi in zip(x, y, strict=True)])
    cmds = {}
    for s, lw in laws.items():
        for mode, course in (("actual", chi), ("ideal", None)):
            c = lw.command(x, y, course, v)
            cmds[(s, mode)] = c
            fin = np.isfinite(c.course) & np.isfinite(c.course_rate)
            nan = np.isnan(c.course) & np.isnan(c.course_rate)
            if np.any(defined & ~fin):
                i = int(np.flatnonzero(defined & ~fin)[0])
                rep.failures.append(f"direction {s}, {mode} course: non-finite output at "
                                    f"x={x[i]:.6g}, y={y[i]:.6g}")
            if np.any(~defined & ~nan):
                rep.failures.append(f"direction {s}, {mode} course: undefined state must give NaN")
            ok = fin & defined
            if np.any((c.course[ok] < -math.pi) | (c.course[ok] >= math.pi)):
                rep.failures.append(f"direction {s}: course command outside [-pi, pi)")
    ok = defined
    if np.allclose(cmds[(1, "actual")].course_rate[ok], cmds[(-1, "actual")].course_rate[ok]) \
            and np.allclose(cmds[(1, "ideal")].course[ok], cmds[(-1, "ideal")].course[ok]):
        rep.failures.append("directions +1 and -1 give identical commands")
    mx, my, mchi = _mirror(law, x, y, chi)
    for s in laws:
        for mode, course in (("actual", mchi), ("ideal", None)):
            m = laws[-s].command(mx, my, course, v)
            ref = cmds[(s, mode)]
            with np.errstate(invalid="ignore"):
                mirrored = wrap_angles(2 * law.curve.rotation - ref.course)
                dc = np.abs(wrap_angles(m.course - mirrored))
            tol = 1e-7 * (1.0 + np.abs(ref.course_rate))
            bad = ok & ((dc > 1e-7) | (np.abs(m.course_rate + ref.course_rate) > tol))
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                rep.failures.append(f"mirror symmetry broken ({mode} course, direction {s}) at "
                                    f"x={x[i]:.6g}, y={y[i]:.6g}")
    if convergence:
        _check_convergence(rep, laws, size, speed, inside, outside, t_final, tube,
                           simulate, Kinematic(speed=speed))
    return _finish(rep, strict)


def _check_convergence(rep, laws, size, speed, inside, outside, t_final, tube, simulate,
                       vehicle):
    law = laws[1]
    try:
        from glass_guidance.laws.registry import near_orbit_rate

        rate = near_orbit_rate(law, speed)
    except (ValueError, KeyError):
        rate = speed / size
    if t_final is None:
        t_final = 3.0 * size / speed + 25.0 / rate
    eps = 0.005 * size if tube is None else tube
    cx, cy = law.curve.center
    b = math.radians(-29.0)
    starts = np.array([[cx + f * size * math.cos(b), cy + f * size * math.sin(b)]
                       for f in (inside, outside)])
    for s, lw in laws.items():
        res = simulate(lw, vehicle, starts, t_final=t_final, tube=eps, record=True,
                       record_dt=0.5)
        for i, where in enumerate(("inside", "outside")):
            m = res.metrics.iloc[i]
            run = res.run(i)
            g = np.unwrap(run["gamma"])
            circ = float(np.sign(g[-1] - g[max(0, len(g) - 20)]))
            rep.convergence.append({"direction": s, "start": where, "status": m["status"],
                                    "tube_entry_time_s": float(m["tube_entry_time_s"]),
                                    "final_error_m": float(m["final_error_m"])})
            tag = f"convergence from {where}, direction {s}"
            if m["status"] != "ok":
                rep.failures.append(f"{tag}: status {m['status']}")
            elif not math.isfinite(m["tube_entry_time_s"]):
                rep.failures.append(
                    f"{tag}: never entered the {eps:.3g} m tube in {t_final:.4g} s")
            elif abs(m["final_error_m"]) > eps:
                rep.failures.append(
                    f"{tag}: ends outside the tube (e = {m['final_error_m']:.3g} m)")
            elif circ != s:
                rep.failures.append(f"{tag}: circulates the wrong way")


def _finish(rep: LawCheckReport, strict: bool) -> LawCheckReport:
    if strict and rep.failures:
        raise AssertionError(f"law {rep.law!r} failed its checks:\n  " + "\n  ".join(rep.failures))
    return rep
