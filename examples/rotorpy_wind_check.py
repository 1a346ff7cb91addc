"""RotorPy wind cross-check: GLASS on RotorPy's quadrotor and on our OS4 in the same 2 m/s wind.

The small-quad circle case (10 m circle, 3 m/s, k_G = 0.2 1/m, from rest at (30, 0, 2) m, 60 s)
in a steady 2 m/s wind blowing toward East, flown twice:

* on RotorPy's Hummingbird (``drag = true``: RotorPy's wind acts through its aerodynamics),
  whose ``SE3Control`` velocity loop has no integrator and no wind feed-forward, so its drag
  lag changes with the air-relative velocity around the orbit;
* on our OS4 (``examples/os4_small_quad_wind.toml``: linear drag on the air-relative velocity,
  compensated from the known wind by the cascade).

Prints the largest |e| over the settled part of each flight (t >= 30 s, more than one orbit).
Run from the repository root (needs the rotorpy extra): ``python examples/rotorpy_wind_check.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glass_guidance.io.scenario import load_scenario
from glass_guidance.run import run_scenario
from glass_guidance.sim.rotorpy_flight import fly_rotorpy
from glass_guidance.vehicles.rotorpy_vehicle import RotorPy

OS4_SCENARIO = Path(__file__).with_name("os4_small_quad_wind.toml")
#: the settled part of the flights [s]
SETTLED = 30.0
T_FINAL = 60.0


def _settled_error(t, e) -> float:
    t, e = np.asarray(t), np.asarray(e)
    return float(np.max(np.abs(e[t >= SETTLED])))


def measure() -> dict:
    """Fly both; returns the scenario, both summaries and the settled max |e| [m] of each."""
    scenario = load_scenario(OS4_SCENARIO)
    law, os4 = scenario.build()
    wind = (*os4.wind, 0.0)
    quad = RotorPy(speed=os4.speed, target_altitude=os4.target_altitude, drag=True, wind=wind)
    start = tuple(float(v) for v in scenario.to_dict()["initial"]["position"])
    rec = fly_rotorpy(law, quad, start, T_FINAL)
    rp_summary, rp_series = rec.evaluate(law.curve, tube=0.5, steady_window=20.0)
    os4_run = run_scenario(scenario)
    return {
        "law": law, "os4": os4, "rotorpy": quad, "start": start,
        "rotorpy_summary": rp_summary, "os4_summary": os4_run.summary,
        "rotorpy_max_e_m": _settled_error(rp_series["t"], rp_series["e"]),
        "os4_max_e_m": _settled_error(os4_run.timeseries["t"], os4_run.timeseries["e"]),
    }


def main() -> None:
    m = measure()
    print(f"wind {m['os4'].wind} m/s on the {m['law'].curve.radius:g} m circle at "
          f"{m['os4'].speed:g} m/s; max |e| for t >= {SETTLED:g} s:")
    print(f"  RotorPy hummingbird (drag on):      {m['rotorpy_max_e_m']:.3f} m "
          f"(tube entry {m['rotorpy_summary']['tube_entry_time_s']:.2f} s, "
          f"flown speed {m['rotorpy_summary']['flown_speed_m_s']:.2f} m/s)")
    print(f"  OS4 (linear drag, compensated):     {m['os4_max_e_m']:.1e} m "
          f"(tube entry {m['os4_summary']['tube_entry_time_s']:.2f} s)")


if __name__ == "__main__":
    main()
