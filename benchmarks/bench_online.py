"""Benchmark: one ``Guidance.update`` called from Python on a scalar state, against ``law.command``.

Cases: GLASS (k_G = 0.02 1/m, CCW) on an ellipse (a = 250 m, b = 150 m) and on a circle
(r = 200 m), each in the ENU and the NED frame, ``face-curve`` yaw and an altitude target, plus
ArduPilot L1 (with its anti-indecision latch) on the circle. Every case cycles over 64 states
(positions on a ring around the curve, velocities at 20 m/s in varied directions, 3-D) so the
timings are not of one cached branch. The script prints the median wall time per update over
``--repeat`` timeit runs of ``--number`` calls each (after a warm-up that compiles), the
median per scalar call of ``law.command(x, y, course, speed)`` measured in the same run, and
their ratio.

Usage: ``python benchmarks/bench_online.py [--number 100000] [--repeat 7]``
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import timeit

from glass_guidance.geometry.curves import Circle, Ellipse
from glass_guidance.laws.glass import Glass
from glass_guidance.laws.l1_loiter import L1Loiter
from glass_guidance.online import Guidance

TARGET_US = 5.0
SPEED = 20.0


def _states(n: int, frame: str) -> list[tuple[float, tuple, tuple]]:
    out = []
    for i in range(n):
        a = 2.0 * math.pi * i / n
        x, y, z = 400.0 * math.cos(a), 300.0 * math.sin(a), 10.0 + i % 3
        c = 1.7 * a + 0.4
        vx, vy, vz = SPEED * math.cos(c), SPEED * math.sin(c), 0.1
        if frame == "ned":
            out.append((0.01 * i, (y, x, -z), (vy, vx, -vz)))
        else:
            out.append((0.01 * i, (x, y, z), (vx, vy, vz)))
    return out


def _median_us(stmt, number: int, repeat: int) -> float:
    times = timeit.repeat(stmt, number=number, repeat=repeat)
    return statistics.median(times) / number * 1e6


def bench_update(law, frame: str, number: int, repeat: int) -> float:
    g = Guidance(law, frame=frame, speed=SPEED, yaw="face-curve", altitude=10.0)
    cyc = itertools.cycle(_states(64, frame))
    nxt = cyc.__next__
    upd = g.update

    def call() -> None:
        t, p, v = nxt()
        upd(t, p, v)

    for _ in range(1000):
        call()
    # the state cycling itself, timed alone and subtracted
    def cycle_only() -> None:
        t, p, v = nxt()

    return _median_us(call, number, repeat) - _median_us(cycle_only, number, repeat)


def bench_command(law, number: int, repeat: int) -> float:
    states = _states(64, "enu")
    cyc = itertools.cycle(states)
    nxt = cyc.__next__

    def call() -> None:
        t, p, v = nxt()
        law.command(p[0], p[1], math.atan2(v[1], v[0]), SPEED)

    for _ in range(100):
        call()
    return _median_us(call, number, repeat)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--number", type=int, default=100_000, help="calls per timeit run")
    ap.add_argument("--repeat", type=int, default=7, help="timeit runs (median reported)")
    args = ap.parse_args()
    circle = Circle(radius=200.0)
    cases = [("GLASS ellipse", Glass(Ellipse(a=250.0, b=150.0), k=0.02)),
             ("GLASS circle", Glass(circle, k=0.02)),
             ("L1 circle (latched)", L1Loiter(circle))]
    print(f"Guidance.update per scalar call (median of {args.repeat} x {args.number} calls), "
          f"vs law.command per scalar call (median of {args.repeat} x {args.number // 50})")
    print(f"{'case':<22}{'frame':<7}{'update [us]':>13}{'command [us]':>14}{'ratio':>9}"
          f"{'<= 5 us':>9}")
    worst = 0.0
    for name, law in cases:
        cmd = bench_command(law, max(1, args.number // 50), args.repeat)
        for frame in ("enu", "ned"):
            upd = bench_update(law, frame, args.number, args.repeat)
            worst = max(worst, upd)
            print(f"{name:<22}{frame:<7}{upd:>13.2f}{cmd:>14.1f}{cmd / upd:>8.0f}x"
                  f"{'yes' if upd <= TARGET_US else 'NO':>9}")
    print(f"worst update: {worst:.2f} us per call (target <= {TARGET_US:g} us): "
          f"{'met' if worst <= TARGET_US else 'NOT met'}")


if __name__ == "__main__":
    main()
