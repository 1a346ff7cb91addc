"""Tutorial: step-by-step guidance with :class:`glass_guidance.online.Guidance`.

The batch simulator integrates a law and a vehicle model together. A flight stack (or another
simulator) instead owns the loop: at each control tick it measures the state and asks the
guidance for a setpoint. :class:`~glass_guidance.online.Guidance` does that: ``update(t,
position, velocity)`` returns a :class:`~glass_guidance.online.Setpoint` with the commanded
course and its rate, a velocity setpoint of the nominal speed along that course, the
acceleration feed-forward V·χ̇_d, an altitude hold, a yaw setpoint, the standoff geometry
(e, γ, d) and a status. It never raises on a bad state: the status says what went wrong.

Run it from the repository root: ``python docs/tutorials/online_guidance.py``.
"""

import math

import numpy as np

from glass_guidance import Circle, Glass
from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.core.frames import enu_from_ned, ned_from_enu
from glass_guidance.online import Guidance

SPEED, K, TUBE, DT = 20.0, 0.02, 0.05, 0.01


def fly(guidance: Guidance, p0, t_final: float):
    """Close the loop in plain Python: the vehicle flies the velocity setpoint exactly
    (midpoint rule, step DT). Returns times and errors."""
    p = np.array(p0, dtype=float)
    times, errors = [], []
    t = 0.0
    n = p.size  # 2 (planar) or 3 components
    v = np.zeros(n)
    while t <= t_final:
        sp = guidance.update(t, p, v)
        times.append(t)
        errors.append(sp.error)
        v_sp = np.array(sp.velocity[:n])
        sp_half = guidance.update(t + 0.5 * DT, p + 0.5 * DT * v_sp, v_sp)
        v = np.array(sp_half.velocity[:n])
        p = p + DT * v
        t += DT
    return np.array(times), np.array(errors)


def first_entry(t, e, tube):
    """First time |e| <= tube, linearly interpolated between samples."""
    i = int(np.argmax(np.abs(e) <= tube))
    a, b = abs(e[i - 1]), abs(e[i])
    return t[i - 1] + (a - tube) / (a - b) * (t[i] - t[i - 1])


def main() -> None:
    law = Glass(curve=Circle(radius=200.0), k=K, direction=1)

    # 1. one update: the setpoint at the paper's outside start, at rest, 10 m up
    guidance = Guidance(law, speed=SPEED, altitude=10.0, yaw="face-curve")
    sp = guidance.update(0.0, [450.0, -250.0, 10.0], [0.0, 0.0, 0.0])
    print(f"course {math.degrees(sp.course):.2f} deg, rate {sp.course_rate:.5f} rad/s, "
          f"velocity {np.round(sp.velocity, 3)} m/s, yaw {math.degrees(sp.yaw):.2f} deg, "
          f"e = {sp.error:.2f} m, status {sp.status}")
    # at rest the law is evaluated along the commanded course at the nominal speed:
    assert abs(sp.course - law.command(450.0, -250.0, None, SPEED).course) < 1e-12
    assert abs(math.hypot(*sp.velocity[:2]) - SPEED) < 1e-9

    # 2. close the loop in Python (a vehicle that flies the velocity setpoint exactly is ideal
    #    kinematics): the tube entry matches Theorem 3
    planar = Guidance(law, speed=SPEED)
    t, e = fly(planar, [450.0, -250.0], 40.0)
    t_loop = first_entry(t, e, TUBE)
    t_cf = float(tube_entry_time(e[0], K, SPEED, TUBE))
    print(f"closed loop in Python: tube entry {t_loop:.3f} s, Theorem 3 {t_cf:.3f} s")
    assert abs(t_loop - t_cf) < 0.02

    # 3. PX4 / ArduPilot frame: frame="ned" takes and returns north-east-down, angles
    #    clockwise from North; it is the same guidance, converted at the edge
    ned = Guidance(law, speed=SPEED, frame="ned", altitude=10.0)
    p_ned = ned_from_enu(450.0, -250.0, 10.0)
    sp_ned = ned.update(0.0, p_ned, (0.0, 0.0, 0.0))
    v_enu = enu_from_ned(*sp_ned.velocity)
    print(f"NED course {math.degrees(sp_ned.course):.2f} deg (clockwise from North) = ENU "
          f"{math.degrees(sp.course):.2f} deg (counter-clockwise from East)")
    assert np.allclose(v_enu, sp.velocity, atol=1e-9)
    assert abs(math.degrees(sp_ned.course) - (90.0 - math.degrees(sp.course))) % 360 < 1e-9

    # 4. a bad state never raises: the status says what happened and the command stays finite
    for pos in ([0.0, 0.0], [math.nan, 1.0]):
        bad = planar.update(1.0, pos, [20.0, 0.0])
        print(f"position {pos}: status {bad.status}, course finite: "
              f"{math.isfinite(bad.course)}")
        assert bad.status != "ok" and math.isfinite(bad.course)

    # 5. wind: a known vector, or the raw measurements (ground velocity, heading, air speed)
    #    feeding an online estimate; the setpoint's course stays the ground course, `heading`
    #    is what a fixed-wing flies through the air mass
    wind, psi = (6.0, -4.0), 2.0
    v_ground = (SPEED * math.cos(psi) + wind[0], SPEED * math.sin(psi) + wind[1])
    known = Guidance(law, speed=SPEED, wind=wind)
    est = Guidance(law, speed=SPEED, wind="estimate", wind_tau=5.0)
    for i in range(3):
        sp_k = known.update(0.1 * i, [450.0, -250.0], v_ground)
        sp_e = est.update(0.1 * i, [450.0, -250.0], v_ground, heading=psi, airspeed=SPEED)
    print(f"wind estimate {np.round(est.wind, 6)} m/s; course {math.degrees(sp_e.course):.2f} "
          f"deg, heading {math.degrees(sp_e.heading):.2f} deg")
    assert np.allclose(est.wind, wind, atol=1e-9) and abs(sp_e.heading - sp_k.heading) < 1e-9
    assert abs(sp_e.course - planar.update(0.0, [450.0, -250.0], v_ground).course) < 1e-12


if __name__ == "__main__":
    main()
