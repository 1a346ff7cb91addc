"""One compiled online update serves every built-in law (the law's index in its block), as the
integrators do: each law gets exactly the setpoints of an update specialised on it, and a
plug-in law (defined outside the package) keeps an update of its own."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle
from glass_guidance.laws import dispatch
from glass_guidance.laws.base import LAWS
from glass_guidance.laws.registry import make_law
from glass_guidance.online import Guidance, step

CIRCLE = Circle(radius=200.0)


def _kernel(name: str, stateful: bool):
    cls = LAWS[name]
    return cls.stateful_kernel if stateful and cls.stateful_kernel is not None else cls.kernel


def test_every_built_in_law_shares_one_update():
    table = dispatch.law_table(LAWS, stateful=True)
    names = LAWS.names()
    got = {n: step.update_kernel(_kernel(n, True), LAWS[n].stateful_kernel is not None)
           for n in names}
    assert len({id(u) for u, _ in got.values()}) == 1  # one update, the simulator's table
    assert sorted(i for _, i in got.values()) == list(range(len(table)))
    for n, (_, i) in got.items():
        kernel = _kernel(n, True)
        assert table[i][0] is getattr(kernel, "__func__", kernel)
    # the unlatched L1 (Guidance(stateful=False)) is not in that table: the table of every
    # law's own kernel serves it (and would serve any law asked for without its memory)
    kernel = getattr(LAWS["l1"].kernel, "__func__", LAWS["l1"].kernel)
    unlatched, i = step.update_kernel(kernel, False)
    assert unlatched is not got["glass"][0]
    assert dispatch.law_table(LAWS, stateful=False)[i] == (kernel, False)


def _fly(guidance: Guidance, n: int = 60) -> np.ndarray:
    """Setpoints of a short closed loop: the vehicle flies each commanded velocity for 0.1 s."""
    p = np.array([450.0, -250.0, 10.0])
    v = np.array([-20.0, 0.0, 0.0])
    rows = []
    for k in range(n):
        sp = guidance.update(0.1 * k, tuple(p), tuple(v))
        rows.append([sp.course, sp.course_rate, *sp.velocity, *sp.acceleration, sp.yaw,
                     sp.yaw_rate, sp.error, sp.range, sp.heading, sp.status_code])
        if all(math.isfinite(c) for c in sp.velocity):
            v = np.array(sp.velocity)
        p = p + 0.1 * v
    return np.array(rows)


@pytest.mark.parametrize("name, stateful", [("glass", True), ("l1", True), ("l1", False),
                                            ("npfg", True)])
def test_the_shared_update_gives_a_law_the_setpoints_of_its_own(monkeypatch, name, stateful):
    law = make_law(name, CIRCLE)
    shared = _fly(Guidance(law, speed=20.0, stateful=stateful))
    # the law it ran is the one asked for: another law's setpoints differ
    other = _fly(Guidance(make_law("nelson" if name == "glass" else "glass", CIRCLE),
                           speed=20.0))
    assert not np.array_equal(other, shared)
    # the same law with every table emptied: an update bound to this law alone (index 0);
    # the memo is cleared inside and after, so no other test sees those updates
    with monkeypatch.context() as patch:
        patch.setattr(step, "law_table", lambda laws, stateful: ())
        step.update_kernel.cache_clear()
        try:
            g = Guidance(law, speed=20.0, stateful=stateful)
            assert g._update is not step._update(dispatch.law_table(LAWS, stateful=True))
            own = _fly(g)
        finally:
            step.update_kernel.cache_clear()
    np.testing.assert_array_equal(shared, own)
    assert np.isfinite(shared).all()
