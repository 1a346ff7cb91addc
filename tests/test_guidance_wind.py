"""Guidance in a wind: a known wind vector or the raw measurements (ground velocity, heading,
air speed) feeding an online estimate; the ground-course / heading semantics of the setpoint;
the NED edge; laws that take no wind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.core.angles import wrap_angle
from glass_guidance.geometry import Circle
from glass_guidance.laws import Glass
from glass_guidance.laws.arcsine import Arcsine
from glass_guidance.laws.npfg import Npfg
from glass_guidance.online import Guidance

V, R, K = 20.0, 200.0, 0.02
WIND = (6.0, -4.0)
TAU, DT = 5.0, 0.02
SIG_V, SIG_PSI, SIG_VA = 0.3, 0.005, 0.2  # ground velocity per component, heading, air speed
CURVE = Circle(radius=R)


def _law(**kw) -> Glass:
    return Glass(curve=CURVE, k=K, **kw)


def _steady_std() -> float:
    """Steady std of each estimated wind component [m/s] (the estimator's closed form): the
    wind measurement v_g − V_a (cos ψ, sin ψ) has per-component variance σ_v² + (σ_a² +
    (V σ_ψ)²)/2 (air-speed noise along the heading, heading noise across it, over all
    headings), filtered by α = 1 − exp(−Δt/τ)."""
    sig_m = math.sqrt(SIG_V**2 + 0.5 * (SIG_VA**2 + (V * SIG_PSI) ** 2))
    alpha = -math.expm1(-DT / TAU)
    return sig_m * math.sqrt(alpha / (2.0 - alpha))


def _fly(t_final: float = 150.0, seed: int = 0):
    """A fixed-wing (heading loop ψ̇ = ψ̇_d + 5 (ψ_d − ψ), air speed V) in WIND, flying the
    ``heading`` of a Guidance that estimates the wind from noisy measurements; a second
    Guidance with the known wind sees the same measured states. Yields per update (t, true
    position, estimating setpoint, known-wind setpoint, estimate)."""
    rng = np.random.default_rng(seed)
    est = Guidance(_law(), speed=V, wind="estimate", wind_tau=TAU)
    known = Guidance(_law(), speed=V, wind=WIND)
    p = np.array([R + 150.0, -80.0])
    psi = 1.0
    for i in range(int(round(t_final / DT))):
        t = i * DT
        vg = V * np.array([math.cos(psi), math.sin(psi)]) + WIND
        v_meas = tuple(vg + SIG_V * rng.normal(size=2))
        psi_meas = psi + SIG_PSI * rng.normal()
        va_meas = V + SIG_VA * rng.normal()
        sp = est.update(t, tuple(p), v_meas, heading=psi_meas, airspeed=va_meas)
        sk = known.update(t, tuple(p), v_meas)
        yield t, p.copy(), sp, sk, est.wind
        psi += DT * (sp.heading_rate + 5.0 * wrap_angle(sp.heading - psi))
        p = p + DT * vg


def test_estimate_converges_within_the_steady_bound_and_the_orbit_holds():
    """After 5τ the estimate is within 5 steady standard deviations of the true wind per
    component (std 0.0152 m/s by the closed form, bound 0.076 m/s; measured largest deviation
    0.042-0.058 m/s over seeds 0-2), and the fixed-wing flying the setpoint's heading holds the
    circle (|e| < 0.2 m over the last 50 s; measured 0.10-0.14 m, the ground-velocity noise
    driving the course rate)."""
    bound = 5.0 * _steady_std()
    dev, err = [], []
    for t, _, sp, _, w in _fly():
        assert sp.status == "ok"
        if t >= 5.0 * TAU:
            dev.append(np.subtract(w, WIND))
        if t >= 100.0:
            err.append(sp.error)
    dev = np.abs(np.array(dev))
    assert dev.max() < bound, (dev.max(), bound)
    assert np.max(np.abs(err)) < 0.2


def test_estimate_gives_the_known_wind_setpoints_once_converged():
    """Once converged, the ground course and its rate equal the known-wind ones (GLASS's ground
    course does not depend on the wind when moving), and the heading differs by at most the
    heading's sensitivity to the wind times the estimate's 5-σ error: |∂ψ/∂w| ≤ (1 + |w|/V_a)
    / (V_a − |w|) at air speed V_a, so tol = 5 √2 σ (1 + |w|/(V−|w|)) / (V − |w|)
    (measured largest heading difference 2.0-2.4e-3 rad over seeds 0-2, tol 0.014 rad)."""
    w = math.hypot(*WIND)
    vmin = V - w - 3.0 * SIG_VA
    tol = 5.0 * math.sqrt(2.0) * _steady_std() * (1.0 + w / vmin) / vmin
    worst = 0.0
    for t, _, sp, sk, _ in _fly(t_final=80.0, seed=1):
        if t < 5.0 * TAU:
            continue
        assert sp.course == pytest.approx(sk.course, abs=1e-9)
        assert sp.course_rate == pytest.approx(sk.course_rate, abs=1e-9)
        assert sp.velocity == pytest.approx(sk.velocity, abs=1e-8)
        worst = max(worst, abs(wrap_angle(sp.heading - sk.heading)))
    assert worst < tol, (worst, tol)
    assert worst > 0.0  # the heading does use the wind


def test_heading_flies_the_ground_course_in_the_wind():
    """Moving or from hover, the air velocity V_a (cos ψ, sin ψ) plus the wind points along the
    setpoint's (ground) course; without a wind heading = course."""
    g = Guidance(_law(), speed=V, wind=WIND)
    calm = Guidance(_law(), speed=V)
    rng = np.random.default_rng(2)
    for _ in range(50):
        p = tuple(rng.uniform(-500.0, 500.0, size=2))
        psi, va = rng.uniform(-math.pi, math.pi), rng.uniform(0.7 * V, 1.2 * V)
        v = ((va * math.cos(psi) + WIND[0], va * math.sin(psi) + WIND[1])
             if rng.random() < 0.8 else (0.0, 0.0))
        sp, sc = g.update(0.0, p, v), calm.update(0.0, p, v)
        assert sp.ok and sc.ok
        va = math.hypot(v[0] - WIND[0], v[1] - WIND[1]) if math.hypot(*v) > 0.5 else V
        gx, gy = va * math.cos(sp.heading) + WIND[0], va * math.sin(sp.heading) + WIND[1]
        assert abs(wrap_angle(math.atan2(gy, gx) - sp.course)) < 1e-12
        assert (sc.heading, sc.heading_rate) == (sc.course, sc.course_rate)
        if math.hypot(*v) > 0.5:  # moving: the ground course is GLASS's, wind or not
            assert sp.course == pytest.approx(sc.course, abs=1e-12)
            assert sp.course_rate == pytest.approx(sc.course_rate, rel=1e-9, abs=1e-12)


def test_rate_law_in_wind_reports_the_current_heading():
    law = Npfg(curve=CURVE)
    g = Guidance(law, speed=V, wind=WIND)
    v = (12.0, 9.0)
    sp = g.update(0.0, (250.0, 30.0), v)
    assert sp.ok
    assert sp.course == pytest.approx(math.atan2(v[1], v[0]), abs=1e-12)
    assert sp.heading == pytest.approx(math.atan2(v[1] - WIND[1], v[0] - WIND[0]), abs=1e-12)
    # the commanded turn rate is the heading rate; the ground course turns at V_a ψ̇ cos / V_g
    va = math.hypot(v[0] - WIND[0], v[1] - WIND[1])
    assert sp.course_rate == pytest.approx(
        va * sp.heading_rate * math.cos(sp.heading - sp.course) / math.hypot(*v), rel=1e-12)
    assert Guidance(Npfg(curve=CURVE, wind=WIND), speed=V).update(
        0.0, (250.0, 30.0), v).heading_rate == pytest.approx(sp.heading_rate, rel=1e-12)


@pytest.mark.parametrize("estimate", [False, True])
def test_ned_mirrors_enu(estimate):
    """The same flight given in ENU and in NED (positions/velocities swapped, headings
    π/2 − ψ, the wind as (north, east)) gives mirrored-identical setpoints and wind."""
    kw = {"wind": "estimate"} if estimate else {}
    enu = Guidance(_law(), speed=V, altitude=50.0, **kw)
    ned = Guidance(_law(), speed=V, altitude=50.0, frame="ned", **kw)
    if not estimate:
        enu.set_wind(*WIND)
        ned.set_wind(WIND[1], WIND[0])
    rng = np.random.default_rng(3)
    for i in range(40):
        x, y, z = rng.uniform(-400.0, 400.0), rng.uniform(-400.0, 400.0), 45.0
        psi = rng.uniform(-math.pi, math.pi)
        vx, vy = V * math.cos(psi) + WIND[0] + rng.normal(), V * math.sin(psi) + WIND[1]
        a = enu.update(0.1 * i, (x, y, z), (vx, vy, 0.5), heading=psi, airspeed=V)
        b = ned.update(0.1 * i, (y, x, -z), (vy, vx, -0.5), heading=math.pi / 2 - psi,
                       airspeed=V)
        assert a.ok and b.ok
        assert ned.wind == pytest.approx(enu.wind[::-1], abs=1e-12)
        for f in ("course", "heading", "yaw", "gamma"):
            assert abs(wrap_angle(getattr(b, f) - (math.pi / 2 - getattr(a, f)))) < 1e-12, f
        for f in ("course_rate", "heading_rate", "yaw_rate"):
            assert getattr(b, f) == pytest.approx(-getattr(a, f), rel=1e-12, abs=1e-15), f
        va, vb = a.velocity, b.velocity
        assert vb == pytest.approx((va[1], va[0], -va[2]), abs=1e-12)
        assert (b.error, b.range) == pytest.approx((a.error, a.range), abs=1e-9)
    if estimate:
        assert enu.wind != (0.0, 0.0)


@pytest.mark.parametrize("law", [Arcsine(curve=CURVE), _law(wind_correction=False)],
                         ids=["arcsine", "glass-uncorrected"])
@pytest.mark.parametrize("wind", [(1.0, 0.0), "estimate"])
def test_law_without_wind_rejects_a_wind_in_one_line(law, wind):
    with pytest.raises(ValueError, match=r"^wind: the \w+ law takes no wind") as info:
        Guidance(law, speed=V, wind=wind)
    assert "\n" not in str(info.value)
    g = Guidance(law, speed=V)
    assert g.wind is None
    with pytest.raises(ValueError, match="^wind:"):
        g.set_wind(1.0, 0.0)


@pytest.mark.parametrize("wind, match", [((1.0,), "wind must be two numbers"),
                                         ((1.0, math.nan), "wind must be two finite"),
                                         ("guess", "wind must be None"),
                                         ("estimate", "wind_tau")])
def test_bad_wind_arguments_name_the_field(wind, match):
    with pytest.raises(ValueError, match=f"^{match}"):
        Guidance(_law(), speed=V, wind=wind, wind_tau=0.0 if wind == "estimate" else 5.0)


def test_bad_heading_or_airspeed_never_raise_nor_move_the_estimate():
    g = Guidance(_law(), speed=V, wind="estimate")
    p, psi = (300.0, 0.0), 0.4
    v = (V * math.cos(psi) + WIND[0], V * math.sin(psi) + WIND[1])
    assert g.wind == (0.0, 0.0)  # the law's own wind until a valid measurement
    g.update(0.0, p, v, heading=math.nan, airspeed=V)
    assert g.wind == (0.0, 0.0)
    g.update(0.0, p, v, heading=psi, airspeed=V)
    assert g.wind == pytest.approx(WIND, abs=1e-12)
    bad = [(None, V), (psi, None), ("north", V), (psi, "fast"), ([1.0], V), (math.inf, V),
           (psi, math.nan), (psi, -1.0), (psi, math.inf)]
    for i, (h, a) in enumerate(bad):
        sp = g.update(1.0 + i, p, (v[0] + 5.0, v[1]), heading=h, airspeed=a)  # type: ignore
        assert sp.ok
        assert g.wind == pytest.approx(WIND, abs=1e-12), (h, a)
    # a time going back after a reset (a new flight from t = 0) keeps the estimate and works
    g.reset()
    g.update(0.0, p, v, heading=psi, airspeed=V)
    assert g.wind == pytest.approx(WIND, abs=1e-12)
    g.update(0.5, p, (v[0] + 1.0, v[1]), heading=psi, airspeed=V)
    assert g.wind[0] == pytest.approx(WIND[0] - math.expm1(-0.5 / 5.0), abs=1e-12)
    # measurements without estimation are ignored; set_wind replaces the estimate
    g.set_wind(1.0, 2.0)
    assert not g.estimating_wind
    g.update(2.0, p, v, heading=psi, airspeed=V)
    assert g.wind == (1.0, 2.0)


def test_from_scenario_takes_the_wind_or_its_estimate(tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "examples" / "wind_course_loop.toml"
            ).read_text()
    known = tmp_path / "known.toml"
    known.write_text(text)
    g = Guidance.from_scenario(known)
    assert not g.estimating_wind and g.wind == pytest.approx((5.657, 5.657))
    est = tmp_path / "estimate.toml"
    est.write_text(text.replace("velocity = [5.657, 5.657]",
                                "velocity = [5.657, 5.657]\nestimate = true\nestimate_tau = 3.0"))
    g = Guidance.from_scenario(est, frame="ned")
    assert g.estimating_wind and g.wind == (0.0, 0.0)  # the law starts without the true wind
    g.update(0.0, (0.0, 450.0), (10.0, 10.0), heading=math.pi / 4, airspeed=10.0)
    assert g.wind == pytest.approx((10.0 - 10.0 / math.sqrt(2.0),) * 2)
