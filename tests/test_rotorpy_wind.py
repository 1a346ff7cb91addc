"""RotorPy wind cross-check: GLASS on RotorPy's quadrotor and on our OS4 in the same 2 m/s wind
on the small-quad circle case (``examples/rotorpy_wind_check.py``, which the docs cite)."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "rotorpy_wind_check.py"


@pytest.mark.slow  # one 60 s RotorPy flight (about 15 s) and one OS4 run
def test_glass_in_a_2_m_s_wind_on_rotorpy_and_on_the_os4():
    """10 m circle, 3 m/s, k_G = 0.2, from rest at (30, 0, 2) m, wind 2 m/s toward East; max |e|
    over t >= 30 s (more than one 21 s orbit after the tube entry at about 10-12 s):

    * RotorPy Hummingbird (drag on): |e| < 0.5 m, measured 0.378 m. RotorPy's ``SE3Control``
      has no velocity integrator and no wind feed-forward, so its drag lag follows the
      air-relative velocity around the orbit and the error oscillates once per orbit (in calm
      air with drag the error is a constant 0.024 m: the oscillation is the wind's); flown
      speed 2.70 m/s of 3, tube entry 12.4 s.
    * OS4 (linear drag c/m = 0.3 1/s on the air-relative velocity, compensated from the known
      wind): |e| < 2e-5 m, measured 2.6-2.7e-6 m; tube entry 9.83 s.

    The OS4's compensation is the difference: with it the wind leaves the orbit five orders of
    magnitude tighter than RotorPy's uncompensated loop."""
    pytest.importorskip("rotorpy")
    m = runpy.run_path(str(SCRIPT))["measure"]()
    law, os4, quad = m["law"], m["os4"], m["rotorpy"]
    # the same case on both
    assert (law.name, law.curve.radius, law.k, law.direction) == ("glass", 10.0, 0.2, 1)
    assert (quad.speed, quad.target_altitude) == (os4.speed, os4.target_altitude) == (3.0, 2.0)
    assert quad.wind[:2] == os4.wind == (2.0, 0.0) and quad.drag
    assert m["start"] == (30.0, 0.0, 2.0)
    assert m["rotorpy_summary"]["status"] == "ok" and m["os4_summary"]["status"] == "ok"
    assert 0.1 < m["rotorpy_max_e_m"] < 0.5  # bounded, and the wind does act
    assert m["os4_max_e_m"] < 2e-5
    assert m["os4_max_e_m"] < 1e-3 * m["rotorpy_max_e_m"]
