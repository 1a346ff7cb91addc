"""GLASS on a vehicle, step by step: a Guidance object driving a simple course loop (ENU)."""

import math

from glass_guidance import Circle, Glass, Guidance

V, dt = 20.0, 0.01                                    # speed [m/s], control period [s]
g = Guidance(Glass(curve=Circle(radius=200.0), k=0.02), speed=V, frame="enu")
x, y, chi = 450.0, -250.0, math.radians(180.0)        # a vehicle flying west
for i in range(int(60.0 / dt)):
    sp = g.update(i * dt, (x, y), (V * math.cos(chi), V * math.sin(chi)))
    if not sp.ok:
        raise RuntimeError(sp.status)
    # first-order course loop with rate feed-forward, turn rate limited to 0.5 rad/s
    rate = sp.course_rate + 5.0 * math.remainder(sp.course - chi, math.tau)
    chi += dt * max(-0.5, min(0.5, rate))
    x, y = x + dt * V * math.cos(chi), y + dt * V * math.sin(chi)
print(f"t = 60 s: e = {sp.error:+.4f} m, yaw setpoint {math.degrees(sp.yaw):.1f} deg")
