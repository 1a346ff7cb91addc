"""Tutorial: GLASS on RotorPy, an independent 6-DOF quadrotor simulator.

RotorPy (an optional extra: ``pip install "glass-guidance[rotorpy]"``) simulates a multirotor
with its own dynamics, motor model and SE(3) controller. Here it flies its AscTec Hummingbird
airframe: at each 100 Hz control step :class:`glass_guidance.online.Guidance` turns the true
state into a setpoint (velocity of the nominal speed along χ_d, acceleration feed-forward
V·χ̇_d, altitude, yaw towards the curve), and RotorPy's ``SE3Control`` tracks it. The flown
trajectory is then scored with the same metrics as the batch simulator
(:func:`glass_guidance.analysis.trajectory.evaluate_trajectory`).

Run it from the repository root: ``python docs/tutorials/rotorpy_flight.py``.
"""

import numpy as np

from glass_guidance import Circle, Glass
from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.io.scenario import parse_scenario
from glass_guidance.run import run_scenario
from glass_guidance.sim.rotorpy_flight import fly_rotorpy
from glass_guidance.vehicles.rotorpy_vehicle import RotorPy

SPEED, K, TUBE = 3.0, 0.2, 0.5


def main() -> None:
    law = Glass(curve=Circle(radius=10.0), k=K)          # a 10 m standoff circle, CCW
    vehicle = RotorPy(airframe="hummingbird", speed=SPEED, target_altitude=2.0, drag=False)
    record = fly_rotorpy(law, vehicle, start_position=[30.0, 0.0, 2.0], t_final=30.0)
    summary, series = record.evaluate(law.curve, tube=TUBE, steady_window=10.0)

    t_cf = float(tube_entry_time(20.0, K, SPEED, TUBE))  # Theorem 3, e0 = 30 − 10 m
    print(f"RotorPy ({record.wall_time_s:.1f} s of wall time): status {summary['status']}, "
          f"tube entry {summary['tube_entry_time_s']:.2f} s (Theorem 3 at full speed from "
          f"t = 0: {t_cf:.2f} s), steady error {summary['steady_state_error_m'] * 1e3:.2f} mm, "
          f"flown speed {summary['flown_speed_m_s']:.3f} m/s, altitude error "
          f"{summary['altitude_error_m']:.1e} m, peak tilt {summary['peak_tilt_deg']:.1f} deg")
    assert summary["status"] == "ok"
    # from rest the vehicle needs a moment to reach V: slightly later than the closed form
    assert 0.0 < summary["tube_entry_time_s"] - t_cf < 0.5
    assert summary["steady_state_error_m"] < 0.01
    # CCW: the line-of-sight angle increases once on the circle
    late = series["t"].to_numpy() > 15.0
    assert np.all(np.diff(np.unwrap(series["gamma"].to_numpy()[late])) > 0)

    # the same flight as a scenario ([vehicle] model = "rotorpy"), here clockwise and for 20 s;
    # on the command line: glass run examples/rotorpy_circle.toml --out DIR
    scenario = parse_scenario({
        "curve": {"type": "circle", "radius": 10.0},
        "guidance": {"law": "glass", "k": K, "direction": "cw"},
        "vehicle": {"model": "rotorpy", "airframe": "hummingbird", "speed": SPEED,
                    "target_altitude": 2.0},
        "initial": {"position": [30.0, 0.0, 2.0]},
        "run": {"t_final": 20.0, "tube": TUBE, "steady_window": 5.0},
    })
    cw = run_scenario(scenario).summary
    print(f"scenario, clockwise: status {cw['status']}, tube entry "
          f"{cw['tube_entry_time_s']:.2f} s")
    # clockwise mirrors counter-clockwise (the start lies on the axis of symmetry)
    assert abs(cw["tube_entry_time_s"] - summary["tube_entry_time_s"]) < 0.05


if __name__ == "__main__":
    main()
