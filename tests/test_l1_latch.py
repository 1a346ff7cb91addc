"""ArduPilot L1's anti-indecision latch in the batch integrator (one scalar of law memory)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from glass_guidance.geometry import Circle
from glass_guidance.laws import Glass, L1Loiter
from glass_guidance.sim import simulate
from glass_guidance.vehicles import CourseLoop


@dataclasses.dataclass(frozen=True)
class _L1WithoutLatch(L1Loiter):
    stateful_kernel: ClassVar[Any] = None


def _sign_flips(law, n=6):
    """Starts pointing straight out, a slow turn and noisy position measurements, so the
    decision which way to turn is taken again and again while the aircraft points away."""
    starts = np.tile([[400.0, 0.0]], (n, 1))
    res = simulate(law, CourseLoop(speed=20.0, k_chi=5.0, omega_max=0.05), starts, np.zeros(n),
                   t_final=20.0, tube=0.5, record=True, noise_std=5.0,
                   noise_seed=np.arange(n, dtype=np.uint64))
    flips = []
    for i in range(n):
        w = res.run(i)["chi_d_rate"]
        sg = np.sign(w[np.abs(w) > 1e-9])
        flips.append(int(np.sum(sg[1:] != sg[:-1])))
    return flips


def test_latch_keeps_the_turn_direction_when_pointing_out():
    circle = Circle(radius=200.0)
    assert _sign_flips(L1Loiter(curve=circle)) == [0] * 6
    # the same law without its memory changes its mind many times in every run
    assert min(_sign_flips(_L1WithoutLatch(curve=circle))) > 5


def test_stateless_laws_are_unchanged_by_the_memory_slot():
    """A law without a stateful kernel passes the memory through: the same run twice, and the
    stateless L1 equals the latched one where the latch never acts (start on the circle)."""
    law = Glass(curve=Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=5.0)
    a = simulate(law, veh, [[450.0, -250.0]], t_final=30.0, tube=0.05).metrics
    b = simulate(law, veh, [[450.0, -250.0]], t_final=30.0, tube=0.05).metrics
    assert a.equals(b)
    circle = Circle(radius=200.0)
    on = [[200.0, 0.0]]
    m1 = simulate(L1Loiter(curve=circle), veh, on, t_final=30.0, tube=0.05).metrics
    m2 = simulate(_L1WithoutLatch(curve=circle), veh, on, t_final=30.0, tube=0.05).metrics
    assert m1.drop(columns="status").equals(m2.drop(columns="status"))
