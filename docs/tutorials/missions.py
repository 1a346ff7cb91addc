"""Tutorial: flights that change along the way — a planned mission, a moving ship, a wind estimate.

Three scenarios that one run cannot describe with fixed parameters, each flown piece by piece
from the state the previous piece ended in (:mod:`glass_guidance.run.piecewise`):

1. the inspection mission ``glass plan`` writes for a building (approach, then one orbit per
   layer with its altitude change) flown by the OS4 quadrotor, with each leg's metrics;
2. standoff about a ship that follows a piecewise-linear track (``[curve] track``);
3. GLASS on a wind it estimates in flight from noisy ground velocities (``[wind] estimate``).

Run it from anywhere: ``python docs/tutorials/missions.py`` (needs the ``plan`` extra).
"""

import os
import tempfile
from pathlib import Path

import numpy as np

from glass_guidance.io.scenario import load_scenario, parse_scenario
from glass_guidance.planning.footprint import read_footprint
from glass_guidance.planning.plan import make_plan, write_plan
from glass_guidance.run import run_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
OUT = Path(os.environ.get("GLASS_TUTORIAL_OUT", tempfile.mkdtemp()))


def mission() -> None:
    # --8<-- [start:mission]
    footprint = read_footprint(EXAMPLES / "building.geojson")      # lon/lat -> local metres
    plan = make_plan(footprint, standoff=10.0, speed=5.0, omega_max=1.0,
                     layers=[5.0, 10.0, 15.0], vehicle="os4")
    write_plan(plan, OUT / "plan", figure=False)                     # plan.json, mission.toml
    result = run_scenario(load_scenario(OUT / "plan" / "mission.toml"))
    print(f"mission: status {result.summary['status']}, {result.summary['end_time_s']:.0f} s")
    for leg in result.summary["legs"]:
        settle = leg.get("altitude_settle_time_s")
        print(f"  {leg['name']:9s} {leg['start_s']:5.0f}-{leg['end_s']:3.0f} s: "
              f"tube entry {leg['tube_entry_time_s']:5.2f} s, altitude settled "
              f"{settle:5.2f} s, {leg['orbits']:.2f} orbits, steady |e| "
              f"{leg['steady_state_error_m']:.2e} m, peak tilt {leg['peak_tilt_deg']:.1f} deg")
    # --8<-- [end:mission]
    legs = result.summary["legs"]
    assert result.summary["status"] == "ok"
    assert all(leg["orbits"] >= 1.0 for leg in legs[1:])
    assert all(leg["steady_state_error_m"] < 0.01 for leg in legs[1:])


def ship() -> None:
    # --8<-- [start:ship]
    result = run_scenario(load_scenario(EXAMPLES / "moving_track.toml"))
    ts, track = result.timeseries, result.scenario.track
    for end in [*track.t[1:], ts["t"].iloc[-1]]:                     # each segment's last 5 s
        tail = ts[(ts.t > end - 5.0) & (ts.t <= end)]
        print(f"ship: segment ending at {end:5.1f} s: max |e| {np.abs(tail['e']).max():.1e} m")
    # --8<-- [end:ship]
    assert np.abs(ts[ts.t > ts.t.iloc[-1] - 5.0]["e"]).max() < 1e-3


def estimate() -> None:
    # --8<-- [start:estimate]
    base = load_scenario(EXAMPLES / "wind_course_loop.toml").to_dict()
    for label, wind in (("known wind", {}),
                        ("estimated, 0.3 m/s noise", {"estimate": True, "seed": 1,
                                                      "measurement_noise_std": 0.3})):
        data = {**base, "wind": {**base["wind"], **wind}}
        result = run_scenario(parse_scenario(data, "wind"))
        ts = result.timeseries
        tail = np.abs(ts[ts.t > ts.t.iloc[-1] - 40.0]["e"]).max()
        print(f"wind, {label}: tube entry {result.summary['tube_entry_time_s']:.2f} s, "
              f"max |e| over the last 40 s {tail:.1e} m")
    # --8<-- [end:estimate]
    assert tail < 0.1


if __name__ == "__main__":
    mission()
    ship()
    estimate()
