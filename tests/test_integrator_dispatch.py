"""One compiled integrator per vehicle serves every built-in law (the law chosen at run time).

The shared integrator must give each law exactly the results of an integrator specialised on
that law, pick the right law from its index, and leave a plug-in law (defined outside the
package) on an integrator of its own.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from glass_guidance.core import jit_cache
from glass_guidance.core.specialise import cacheable
from glass_guidance.geometry import Circle
from glass_guidance.laws import Glass, dispatch
from glass_guidance.laws.base import LAWS
from glass_guidance.laws.registry import make_law
from glass_guidance.sim import integrator, simulate
from glass_guidance.sim.simulate import _batch_key
from glass_guidance.vehicles import OS4, CourseLoop, Kinematic

CIRCLE = Circle(radius=200.0)
STARTS = np.array([[450.0, -250.0], [-300.0, 520.0], [60.0, 10.0], [0.0, 900.0]])


def _key(name: str, vehicle_type: type = CourseLoop) -> integrator.IntegratorKey:
    vehicle = vehicle_type(speed=20.0)
    return _batch_key(LAWS[name], vehicle_type, vehicle.params())


def test_every_built_in_law_on_a_vehicle_shares_one_integrator():
    names = LAWS.names()
    assert len(names) >= 6
    table = dispatch.law_table(LAWS, stateful=True)
    compiled = [integrator.compiled_key(_key(n)) for n in names]
    # one integrator (the law left to run time) and every law's own index into the table
    assert len({key for key, _ in compiled}) == 1
    assert compiled[0][0].law == table
    assert sorted(i for _, i in compiled) == list(range(len(table)))
    for n, (_, i) in zip(names, compiled, strict=True):
        cls = LAWS[n]
        assert table[i][0] is (cls.stateful_kernel or cls.kernel)
        assert table[i][1] == (cls.stateful_kernel is not None)
    # batch_kernel is that one integrator for each law; another vehicle has its own
    assert len({id(integrator.batch_kernel(_key(n))) for n in names}) == 1
    assert integrator.batch_kernel(_key("glass", Kinematic)) is not \
        integrator.batch_kernel(_key("glass"))
    # what the run reads at run time: the law's index and whether inner stages pass the rate
    run_batch, opts = integrator.prepare(_key("l1"), _run_options())
    assert run_batch is integrator.batch_kernel(_key("l1"))
    assert opts.law == dict((n, i) for n, (_, i) in zip(names, compiled, strict=True))["l1"]
    assert opts.stage_rate == _key("l1").stage_rate


def _run_options():
    from glass_guidance.sim.kernel import RunOptions

    return RunOptions(False, 0.0, 10, 0.01, 1, False, 20.0, 0)


def test_a_later_registration_never_changes_the_compiled_table():
    # a law registered by a user (here a subclass that inherits GLASS's kernel, named to sort
    # first) leaves the table, and so every index, as it was; it flies GLASS's entry
    table = dispatch.law_table(LAWS, stateful=True)
    before = {n: integrator.compiled_key(_key(n)) for n in LAWS.names()}

    class FirstGlass(Glass):
        name = "aaa-first-glass"

    LAWS.register(FirstGlass)
    try:
        assert dispatch.law_table(LAWS, stateful=True) == table
        for n, compiled in before.items():
            assert integrator.compiled_key(_key(n)) == compiled
        assert integrator.compiled_key(_key("aaa-first-glass")) == before["glass"]
        x, y = np.array([450.0, -300.0]), np.array([-250.0, 520.0])
        mine, glass = FirstGlass(CIRCLE).command(x, y), Glass(CIRCLE).command(x, y)
        np.testing.assert_array_equal(mine.course, glass.course)
        np.testing.assert_array_equal(mine.course_rate, glass.course_rate)
    finally:
        del LAWS._classes["aaa-first-glass"]


@nb.njit(cache=False, inline="always")
def _outside_kernel(lp, cp, x, y, chi, speed, ideal):  # pragma: no cover - compiled
    return 0.0, 0.0


def test_a_law_defined_outside_the_package_gets_its_own_integrator():
    key = integrator.integrator_key(_outside_kernel, CourseLoop)
    compiled, index = integrator.compiled_key(key)
    # a table of one: the same dispatch, on this law alone
    assert compiled.law == ((_outside_kernel, False),) and index == 0
    assert compiled.pose is key.pose and compiled.stage_rate == key.stage_rate
    # its dispatch, compiled in memory (never into the cache), is not the built-in laws'
    law_id = integrator._kernels(compiled)["LAW_ID"]
    assert law_id is dispatch.law_dispatch(((_outside_kernel, False),))
    assert not cacheable(law_id)
    assert law_id is not dispatch.law_dispatch(dispatch.law_table(LAWS, stateful=True))
    assert "def run_batch" in integrator.integrator_source(key, cache=False)


def test_one_compiled_dispatch_serves_the_integrators_the_command_and_the_online_update():
    from glass_guidance.laws import base
    from glass_guidance.online import step

    table = dispatch.law_table(LAWS, stateful=True)
    shared = dispatch.law_dispatch(table)
    assert cacheable(shared) == (jit_cache.cache_dir() is not None)
    for vehicle in (CourseLoop, Kinematic, OS4):
        assert integrator._kernels(integrator.compiled_key(_key("glass", vehicle))[0])[
            "LAW_ID"] is shared
    evaluate, index = base._evaluator(Glass.kernel)
    assert evaluate.py_func.__globals__["LAW_ID"] is shared
    assert table[index][0] is Glass.kernel
    update, _ = step.update_kernel(Glass.kernel, False)
    assert update.py_func.__globals__["LAW_ID"] is shared


def test_without_the_cache_every_loop_binds_a_dispatch_compiled_in_memory(monkeypatch):
    # no compile cache: the dispatch runs in memory, so nothing that binds it is cached, and
    # the integrator's text is that of the in-memory module
    monkeypatch.setattr(jit_cache, "cache_dir", lambda: None)
    dispatch.law_dispatch.cache_clear()
    try:
        law_id = dispatch.law_dispatch(dispatch.law_table(LAWS, stateful=True))
        assert not cacheable(law_id)
        source = integrator.integrator_source(_key("glass"))
        assert "def run_batch" in source and "import LAW_ID" not in source
    finally:
        dispatch.law_dispatch.cache_clear()


def test_only_modules_specialised_from_the_package_s_templates_are_trusted(tmp_path):
    # a template outside the package, bound to a package kernel, is cached, but its functions
    # are not cacheable into another loop (its text could import a module the key does not
    # cover); nor is a module that merely carries the specialised modules' name prefix
    import sys
    import types

    from glass_guidance.core.specialise import specialise

    if jit_cache.cache_dir() is None:
        pytest.skip("no compile cache here")
    template = tmp_path / "outside_template.py"
    template.write_text("# >>> bindings\nK = None\nCACHE = False\n# <<< bindings\n"
                        "import numba as nb\n\n\n@nb.njit(cache=CACHE)\ndef f(x):\n"
                        "    return K(x, x)\n")
    from glass_guidance.geometry.kernels import norm2

    ns = specialise(template, {"K": norm2})
    assert ns["__name__"].startswith("glass_guidance_specialised_")
    assert not cacheable(ns["f"])
    fake = types.ModuleType("glass_guidance_specialised_fake")
    fake.__file__ = str(jit_cache.cache_dir() / "specialised" / "fake.py")
    exec("import numba as nb\n\n\n@nb.njit\ndef g(x):\n    return x\n", vars(fake))
    sys.modules[fake.__name__] = fake
    try:
        assert not cacheable(fake.g)
    finally:
        del sys.modules[fake.__name__]
    assert cacheable(dispatch.law_dispatch(dispatch.law_table(LAWS, stateful=True)))


def test_a_law_with_memory_commands_from_its_stateful_entry_after_a_reset():
    # the command of every built-in law is evaluated on the simulator's table, where a law
    # with memory has its stateful kernel: with the state of a reset (0.0) that kernel must
    # command exactly what the law's own kernel does
    table = dispatch.law_table(LAWS, stateful=True)
    memory = [n for n in LAWS.names() if LAWS[n].stateful_kernel is not None]
    assert "l1" in memory
    for name in LAWS.names():
        cls = LAWS[name]
        index = dispatch.command_index(LAWS, table, cls.kernel)
        assert index >= 0 and table[index][0] is (cls.stateful_kernel or cls.kernel)
    assert dispatch.command_index(LAWS, table, _outside_kernel) == -1
    assert dispatch.command_index(LAWS, (), Glass.kernel) == -1
    rng = np.random.default_rng(11)
    for name in memory:
        law = make_law(name, CIRCLE)
        lp, cp = law.params(), CIRCLE.params()
        plain_kernel, memory_kernel = type(law).kernel, type(law).stateful_kernel
        for _ in range(200):
            x, y = rng.uniform(-900.0, 900.0, 2)
            chi, speed = rng.uniform(-np.pi, np.pi), rng.uniform(1.0, 40.0)
            for ideal in (False, True):
                plain = plain_kernel(lp, cp, x, y, chi, speed, ideal)
                reset = memory_kernel(lp, cp, x, y, chi, speed, ideal, 0.0)
                assert plain == reset[:2], (name, x, y, chi, speed, ideal)
                cmd = law.command(x, y, None if ideal else chi, speed)
                assert (float(cmd.course), float(cmd.course_rate)) == plain


def test_a_subclass_replacing_the_kernel_is_not_paired_with_an_inherited_memory_kernel():
    from glass_guidance.laws.l1_loiter import L1Loiter
    from glass_guidance.laws.nelson import nelson_kernel

    table = dispatch.law_table(LAWS, stateful=True)
    nelson = dispatch.law_index(table, nelson_kernel)
    assert nelson >= 0

    class Replaced(L1Loiter):  # as if the package declared it, sorting first
        name = "aaa-replaced"
        kernel = _outside_kernel

    Replaced.__module__ = L1Loiter.__module__
    LAWS.register(Replaced)
    try:
        # its kernel is not the latched L1's, so the latched entry does not serve it
        assert dispatch.command_index(LAWS, table, _outside_kernel) == -1
        # and a built-in kernel such a class flies still maps to its own law's entry
        Replaced.kernel = nelson_kernel
        assert dispatch.command_index(LAWS, table, nelson_kernel) == nelson
    finally:
        del LAWS._classes["aaa-replaced"]
    assert dispatch.command_index(LAWS, table, L1Loiter.kernel) == dispatch.law_index(
        table, L1Loiter.stateful_kernel)


@pytest.fixture
def every_law_on_its_own(monkeypatch):
    """Call to empty the table of built-in laws: each law then compiles loops of its own (the
    evaluator's memo is cleared before and after, so no other test sees them)."""
    from glass_guidance.laws import base

    def empty() -> None:
        for module in (integrator, base):  # where the simulator and the evaluator read it
            monkeypatch.setattr(module, "law_table", lambda laws, stateful: ())
        base._evaluator.cache_clear()

    yield empty
    base._evaluator.cache_clear()


@pytest.mark.parametrize("name, vehicle", [
    ("l1", Kinematic(speed=20.0)),  # memory (its latch); the rate passed at inner stages
    ("arcsine", Kinematic(speed=20.0)),  # stops where it is undefined (infeasible runs)
    ("glass", CourseLoop(speed=20.0)),  # the course loop: its integrator shared with the others
    pytest.param("npfg", OS4(), marks=pytest.mark.slow),  # a composed controller + plant
])
def test_the_shared_integrator_gives_a_law_the_results_of_its_own(every_law_on_its_own, name,
                                                                   vehicle):
    law = make_law(name, CIRCLE)
    veh = vehicle
    kw = dict(t_final=40.0, tube=0.5, dt=0.02, record=True, record_dt=0.5)
    shared = simulate(law, veh, STARTS, **kw)
    key = _batch_key(LAWS[name], type(veh), veh.params())
    assert len(integrator.compiled_key(key)[0].law) > 1
    every_law_on_its_own()
    assert integrator.compiled_key(key)[0].law == ((key.law, key.stateful),)
    own = simulate(law, veh, STARTS, **kw)
    np.testing.assert_array_equal(shared.metric_values, own.metric_values)
    np.testing.assert_array_equal(shared.records, own.records)
    assert list(shared.status) == list(own.status)
    # and the law it ran is the one asked for: another law's results differ
    other = simulate(make_law("nelson" if name == "glass" else "glass", CIRCLE), veh, STARTS,
                     **kw)
    assert not np.array_equal(other.records, shared.records, equal_nan=True)


def test_every_built_in_law_evaluates_through_one_compiled_loop(every_law_on_its_own):
    from glass_guidance.laws import base

    rng = np.random.default_rng(3)
    x, y = rng.uniform(-600.0, 600.0, (2, 50))
    course = rng.uniform(-np.pi, np.pi, 50)
    laws = [make_law(n, CIRCLE) for n in LAWS.names()]
    shared = [law.command(x, y, course, 20.0) for law in laws]
    loops = {base._evaluator(type(law).kernel) for law in laws}
    assert len({id(fn) for fn, _ in loops}) == 1
    shared_loop = next(iter(loops))[0]
    assert sorted(i for _, i in loops) == list(range(len(laws)))
    every_law_on_its_own()
    for law, cmd in zip(laws[:2], shared[:2], strict=True):  # a loop of its own each
        own = law.command(x, y, course, 20.0)
        own_loop, index = base._evaluator(type(law).kernel)
        assert own_loop is not shared_loop and index == 0
        np.testing.assert_array_equal(cmd.course, own.course)
        np.testing.assert_array_equal(cmd.course_rate, own.course_rate)
    assert not np.array_equal(shared[0].course, shared[1].course)
