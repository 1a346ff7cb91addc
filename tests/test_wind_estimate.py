"""The wind estimate from ground velocity, heading and air speed, and GLASS flown on it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle
from glass_guidance.laws import Glass
from glass_guidance.laws.glass import glass_kernel
from glass_guidance.online.wind_estimate import WindEstimator

V = 20.0
WIND = (6.0, -4.0)


def test_exact_measurements_and_step_response():
    est = WindEstimator(tau=2.0)
    assert est.wind == (0.0, 0.0)
    psi = 0.7
    g = (V * math.cos(psi) + WIND[0], V * math.sin(psi) + WIND[1])
    assert est.update(0.0, g, psi, V) == pytest.approx(WIND, abs=1e-12)  # starts at it
    new = (WIND[0] + 3.0, WIND[1])
    g2 = (V * math.cos(psi) + new[0], V * math.sin(psi) + new[1])
    for i in range(1, 201):  # 2 s = τ at Δt = 0.01 s
        w = est.update(0.01 * i, g2, psi, V)
    assert w[0] == pytest.approx(WIND[0] + 3.0 * (1.0 - math.exp(-1.0)), abs=1e-9)
    assert w[1] == pytest.approx(WIND[1], abs=1e-12)
    # bad measurements and repeated times are ignored
    assert est.update(math.nan, g2, psi, V) == w
    assert est.update(2.0, g2, psi, V) == w
    assert est.update(3.0, g2, psi, -1.0) == w
    with pytest.raises(ValueError, match="tau"):
        WindEstimator(tau=0.0)


def test_noise_spread_matches_the_filter():
    rng = np.random.default_rng(4)
    est = WindEstimator(tau=1.0)
    dt, sig = 0.01, 0.5
    alpha = -math.expm1(-dt / est.tau)
    out = []
    for i in range(40000):
        noisy = (V + WIND[0] + sig * rng.normal(), WIND[1] + sig * rng.normal())
        out.append(est.update(i * dt, noisy, 0.0, V))
    w = np.array(out[2000:])
    np.testing.assert_allclose(w.mean(axis=0), WIND, atol=0.02)
    np.testing.assert_allclose(w.std(axis=0), sig * math.sqrt(alpha / (2.0 - alpha)), rtol=0.2)


def _fly(mode: str, seed: int = 0) -> float:
    """A course loop with feed-forward (k_χ = 50 1/s, ω_max = 0.5 rad/s) flown in a loop here,
    GLASS on a 200 m circle; the law sees measured ground velocity (σ 0.3 m/s per component),
    the estimator also measured heading (σ 0.005 rad) and air speed (σ 0.2 m/s). Returns the
    largest |e| [m] over the last 50 s of 150 s."""
    rng = np.random.default_rng(seed)
    curve = Circle(radius=200.0)
    lp = Glass(curve=curve, k=0.02).params().copy()
    cp = curve.params()
    if mode == "known":
        lp[3], lp[4] = WIND
    x, y, psi, dt = 450.0, -250.0, math.pi, 0.01
    est = WindEstimator(tau=5.0)
    worst = 0.0
    for i in range(15000):
        gx, gy = V * math.cos(psi) + WIND[0], V * math.sin(psi) + WIND[1]
        noise = 0.0 if mode == "known" else 1.0
        mg = (gx + noise * 0.3 * rng.normal(), gy + noise * 0.3 * rng.normal())
        w = est.update(i * dt, mg, psi + noise * 0.005 * rng.normal(),
                       V + noise * 0.2 * rng.normal())
        if mode == "estimated":
            lp[3], lp[4] = w
        cmd, rate = glass_kernel(lp, cp, x, y, math.atan2(mg[1], mg[0]), math.hypot(*mg), False)
        new = psi + dt * max(-0.5, min(0.5, rate + 50.0 * math.remainder(cmd - psi, math.tau)))
        mid = 0.5 * (psi + new)
        x += dt * (V * math.cos(mid) + WIND[0])
        y += dt * (V * math.sin(mid) + WIND[1])
        psi = new
        if i * dt > 100.0:
            worst = max(worst, abs(math.hypot(x, y) - 200.0))
    return worst


def test_glass_on_the_estimated_wind_holds_the_circle_under_noise():
    """Stated bound: |e| < 0.1 m with the estimate (measured 0.03-0.04 m), against 1e-4 m with
    the true wind and no noise (this loop's own integration error) and > 10 m uncorrected."""
    assert _fly("known") < 1e-3
    for seed in (0, 1):
        assert _fly("estimated", seed) < 0.1
    assert _fly("uncorrected") > 10.0
