"""A Ctrl-C or SIGTERM that lands inside compiled code is an interruption everywhere: under
``interrupts_outside_compiled_code`` it is raised in the calling frame once the compiled call
has returned (every time, promptly, whoever calls); the helpers find it behind Numba's
SystemError; every broad handler lets it through; and ``glass run``, ``glass compare`` and
``glass sweep`` exit 130 (143) with their one-line message (a sweep keeps its finished
chunks), not a traceback, a crash or an "error" row."""

from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from conftest import GLASS_INTERRUPTED_IN_COMPILED_CODE, INTERRUPT_HOOK

from glass_guidance.cli.errors import Terminated
from glass_guidance.core.interrupts import (
    interruption,
    interrupts_outside_compiled_code,
    raise_if_interrupt,
    surfaced_interrupts,
)

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "glass_guidance"


def _chain(*excs: BaseException, how: str = "__cause__") -> BaseException:
    """``excs[0]`` caused ``excs[1]`` caused ... ; returns the last."""
    for inner, outer in zip(excs, excs[1:], strict=False):
        setattr(outer, how, inner)
    return excs[-1]


@pytest.mark.parametrize("how", ["__cause__", "__context__"])
def test_interruption_is_found_behind_system_errors(how):
    ki = KeyboardInterrupt()
    err = _chain(ki, SystemError("<function> returned a result with an exception set"),
                 SystemError("CPUDispatcher(<f>) returned a result with an exception set"),
                 how=how)
    assert interruption(err) is ki
    assert interruption(ki) is ki
    term = Terminated()
    assert interruption(_chain(term, SystemError("x"))) is term  # SIGTERM keeps its kind


def test_other_errors_are_not_interruptions():
    assert interruption(None) is None
    assert interruption(SystemError("a real bug")) is None
    assert interruption(ValueError("bad input")) is None
    # only SystemError links count: an error raised while handling a Ctrl-C is not one
    assert interruption(_chain(KeyboardInterrupt(), ValueError("x"))) is None
    assert interruption(_chain(KeyboardInterrupt(), RuntimeError("x"), SystemError("y"))) is None
    a, b = SystemError("a"), SystemError("b")
    a.__cause__, b.__cause__ = b, a  # a cycle ends the walk
    assert interruption(a) is None


def test_raise_if_interrupt_and_surfaced_interrupts():
    ki = KeyboardInterrupt()
    err = _chain(ki, SystemError("x"))
    with pytest.raises(KeyboardInterrupt) as got:
        raise_if_interrupt(err)
    assert got.value is ki
    raise_if_interrupt(ValueError("x"))  # returns
    with pytest.raises(KeyboardInterrupt) as got, surfaced_interrupts():
        raise err
    assert got.value is ki
    plain = SystemError("a real bug")
    with pytest.raises(SystemError) as got2, surfaced_interrupts():
        raise plain
    assert got2.value is plain
    with pytest.raises(ValueError), surfaced_interrupts():
        raise ValueError("x")


_PREMISE = """
import os, signal, sys, traceback
import numba.core.serialize as serialize
from glass_guidance.cli.errors import Terminated
calls = []
mode = sys.argv[1]
def handled_here():
    pass
class Memo(dict):  # read by Numba's own _numba_unpickle, once per boxed array
    def __getitem__(self, key):
        calls.append(1)
        if len(calls) == 3 and mode == "both":  # Ctrl-C, then SIGTERM, in one call
            os.kill(os.getpid(), signal.SIGINT)
            handled_here()
        if len(calls) == 4:  # the second array of the second call
            os.kill(os.getpid(), signal.SIGTERM if mode == "both" else signal.SIGINT)
            handled_here()
        return dict.__getitem__(self, key)
serialize._unpickled_memo = Memo(serialize._unpickled_memo)
import numba as nb, numpy as np
from glass_guidance.core.interrupts import interrupts_outside_compiled_code, interruption
@nb.njit
def two(n):
    return np.zeros(n), np.ones(n)
two(3)
def flight():
    for _ in range(100000):
        a, b = two(3)
        assert a.sum() == 0.0 and b.sum() == 3.0
def tracer(frame, event, arg):  # someone else's (a debugger, coverage)
    return None
for _ in range(2):  # twice in one process: nothing is left waiting
    calls.clear()
    try:
        if mode == "default":
            flight()
        else:
            if mode == "traced":
                sys.settrace(tracer)
            with interrupts_outside_compiled_code(Terminated):
                flight()
        print("not-interrupted - - - -")
    except BaseException as exc:
        frames = [f.name for f in traceback.extract_tb(exc.__traceback__)]
        tracing = sys.gettrace() is (tracer if mode == "traced" else None)
        print(type(exc).__name__, type(interruption(exc)).__name__, ",".join(frames),
              len(calls), tracing)
    finally:
        sys.settrace(None)
"""


@pytest.mark.parametrize("how", ["default", "deferred", "traced", "both"])
def test_a_ctrl_c_inside_numbas_callback(how):
    """The premise, on the installed Numba, and the cure: a SIGINT handled while a compiled
    function boxes the second of its two arrays becomes a SystemError under Python's own
    handler; under ``interrupts_outside_compiled_code`` it is a KeyboardInterrupt raised in
    the calling frame right after the call returned whole, every time, with tracing off
    again; a SIGTERM after the Ctrl-C in the same call outranks it. Under someone else's
    tracer the handler raises at once (and leaves the tracer)."""
    res = subprocess.run([sys.executable, "-c", _PREMISE, how], capture_output=True,
                         text=True, timeout=300,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert res.returncode == 0, res.stderr
    rounds = [line.split() for line in res.stdout.splitlines()]
    assert len(rounds) == 2, res.stdout
    for kind, behind, frames, calls, tracing in rounds:
        assert tracing == "True"
        if how in ("deferred", "both"):
            assert kind == ("Terminated" if how == "both" else "KeyboardInterrupt")
            assert frames.split(",")[-2:] == ["flight", "_fire"]
            assert not {"__getitem__", "handled_here", "_numba_unpickle"} & set(
                frames.split(","))
            assert int(calls) == 4
        else:  # (a Numba that propagates it would print KeyboardInterrupt here)
            assert (kind, behind) in (("SystemError", "KeyboardInterrupt"),
                                      ("KeyboardInterrupt", "KeyboardInterrupt"))


@pytest.fixture
def pythons_own_handlers():
    """Python's own SIGINT handler and SIGTERM's default action, as in a fresh process (a
    test worker may have been started with SIGINT ignored)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    old_term = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        signal.signal(signal.SIGTERM, old_term)


def test_a_stale_waiting_interrupt_never_swallows_the_next(pythons_own_handlers):
    from glass_guidance.core import interrupts

    def gone() -> Any:
        return sys._getframe()

    interrupts._pending.update(frame=gone(), raises=KeyboardInterrupt)  # its frame has ended
    with interrupts_outside_compiled_code():
        handler = signal.getsignal(signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            handler(signal.SIGINT, sys._getframe())
        assert not interrupts._pending and sys.gettrace() is None
    interrupts._pending.update(frame=sys._getframe(), raises=Terminated)
    with pytest.raises(Terminated), interrupts_outside_compiled_code():
        pass  # one still waiting when the block ends is raised there
    assert not interrupts._pending and signal.getsignal(signal.SIGINT) is \
        signal.default_int_handler


def test_the_handler_is_only_swapped_for_pythons_own(pythons_own_handlers):
    before = signal.getsignal(signal.SIGINT)
    before_term = signal.getsignal(signal.SIGTERM)
    with interrupts_outside_compiled_code(Terminated):
        ours = signal.getsignal(signal.SIGINT)
        term = signal.getsignal(signal.SIGTERM)
        assert ours is not signal.default_int_handler and callable(ours)
        with interrupts_outside_compiled_code(Terminated):  # nested: the same handlers
            assert signal.getsignal(signal.SIGINT) is ours
            assert signal.getsignal(signal.SIGTERM) is term
        with pytest.raises(Terminated):
            term(signal.SIGTERM, sys._getframe())
        with pytest.raises(KeyboardInterrupt):
            ours(signal.SIGINT, sys._getframe())
    assert signal.getsignal(signal.SIGINT) is before
    assert signal.getsignal(signal.SIGTERM) == before_term
    def custom(signum, frame):
        pass

    for kept in (signal.SIG_IGN, custom):  # an ignored signal stays ignored, a custom handler
        signal.signal(signal.SIGINT, kept)
        signal.signal(signal.SIGTERM, kept)
        try:
            with interrupts_outside_compiled_code(Terminated):
                assert signal.getsignal(signal.SIGINT) == kept
                assert signal.getsignal(signal.SIGTERM) == kept
        finally:
            signal.signal(signal.SIGINT, before)
            signal.signal(signal.SIGTERM, before_term)
    seen: list[bool] = []
    t = threading.Thread(target=lambda: seen.append(_in_thread()))
    t.start()
    t.join()
    assert seen == [True]


def _in_thread() -> bool:
    with interrupts_outside_compiled_code(Terminated):  # no signals outside the main thread
        return True


_SLOW_CALLS = """
import os, signal, sys, threading, time, traceback
import numba as nb, numpy as np
from glass_guidance.core.interrupts import interrupts_outside_compiled_code
@nb.njit(nogil=sys.argv[1] == "nogil")
def slow(n):
    a = np.zeros(n)
    for i in range(n):
        a[i] = np.sin(i) ** 2
    return a, a + 1.0
slow(10)
n = 1
while True:  # about 20 ms a call
    t = time.perf_counter(); slow(n); dt = time.perf_counter() - t
    if dt > 0.02:
        break
    n *= 2
threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
t0 = time.perf_counter()
try:
    with interrupts_outside_compiled_code():
        while time.perf_counter() - t0 < 5.0:
            slow(n)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted after", time.perf_counter() - t0)
"""


@pytest.mark.parametrize("gil", ["gil", "nogil"])
def test_a_ctrl_c_during_long_compiled_calls_is_raised_promptly(gil):
    """A signal that arrives during a long compiled call is handled in the call's boxing
    callback; it is raised as soon as that call returns, not put off again and again."""
    res = subprocess.run([sys.executable, "-c", _SLOW_CALLS, gil], capture_output=True,
                         text=True, timeout=300,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert res.returncode == 0, res.stderr
    words = res.stdout.split()
    assert words[:2] == ["interrupted", "after"], res.stdout
    assert float(words[2]) < 1.0


def test_the_api_raises_a_ctrl_c_inside_compiled_code_as_keyboard_interrupt():
    """``simulate`` called from a script (Python's own SIGINT handler) still turns a Ctrl-C
    inside a compiled callback into a KeyboardInterrupt, at any callback."""
    code = INTERRUPT_HOOK + """
import numpy as np
import glass_guidance as gg
from glass_guidance.laws.glass import Glass
from glass_guidance.sim.simulate import simulate
law, vehicle = Glass(gg.Circle(radius=50.0)), gg.Kinematic(speed=10.0)
try:
    for _ in range(200):
        simulate(law, vehicle, [[100.0, 0.0], [0.0, 120.0]], None, t_final=5.0, dt=0.01,
                 record=True)
    print("not interrupted")
except BaseException as exc:
    print(type(exc).__name__)
"""
    for skip in ("0", "1", "7"):
        env = {**os.environ, "GLASS_TEST_INTERRUPT_WHEN": __file__,
               "GLASS_TEST_INTERRUPT_SKIP": skip}
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=300, env=env,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        assert res.returncode == 0, res.stderr
        assert res.stdout.split() == ["KeyboardInterrupt"], (skip, res.stdout)


def test_every_broad_handler_lets_an_interrupt_through():
    """Each ``except Exception`` in the package (one that reports a failure as a status, a
    row or a warning) starts with ``raise_if_interrupt``."""
    missing = []
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.ExceptHandler) and isinstance(node.type, ast.Name)
                    and node.type.id in ("Exception", "BaseException")):
                first = node.body[0]
                ok = (isinstance(first, ast.Raise) and first.exc is None) or (
                    isinstance(first, ast.Expr) and isinstance(first.value, ast.Call)
                    and getattr(first.value.func, "id", "") == "raise_if_interrupt")
                if node.type.id == "BaseException":
                    ok = ok or any(isinstance(n, ast.Raise) and n.exc is None
                                   for n in ast.walk(node))
                if not ok:
                    missing.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert not missing, missing


def _interrupted(args: list[str], when: str, count: int = 1, sig: str = "SIGINT", skip: int = 0,
                 timeout: float = 600) -> subprocess.CompletedProcess:
    env = {**os.environ, "GLASS_TEST_INTERRUPT_WHEN": when,
           "GLASS_TEST_INTERRUPT_COUNT": str(count), "GLASS_TEST_INTERRUPT_SIGNAL": sig,
           "GLASS_TEST_INTERRUPT_SKIP": str(skip)}
    # SIGINT's default disposition even when the test run was started in the background
    return subprocess.run([*GLASS_INTERRUPTED_IN_COMPILED_CODE, *args], capture_output=True,
                          text=True, timeout=timeout, env=env,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


@pytest.mark.parametrize("sig, code, message, skip", [
    ("SIGINT", 130, "glass: interrupted", 0), ("SIGINT", 130, "glass: interrupted", 9),
    ("SIGTERM", 143, "glass: terminated", 0), ("SIGTERM", 143, "glass: terminated", 9)])
def test_glass_run_interrupted_in_compiled_code(tmp_path, sig, code, message, skip):
    scn = ROOT / "examples" / "os4_paper.toml"
    out = tmp_path / "out"
    res = _interrupted(["run", str(scn), "--out", str(out)], when=str(scn), sig=sig,
                       skip=skip)
    assert res.returncode == code, res.stderr
    assert res.stderr.strip().splitlines() == [message]
    assert not out.exists()


def test_glass_compare_interrupted_in_compiled_code_exits_130(tmp_path):
    spec = ROOT / "examples" / "compare.toml"
    out = tmp_path / "out"
    res = _interrupted(["compare", str(spec), "--out", str(out), "--no-progress"],
                       when=str(spec))
    assert res.returncode == 130, res.stderr + res.stdout
    assert res.stderr.strip().splitlines()[-1] == "glass: interrupted"
    assert "Traceback" not in res.stderr
    assert not out.exists()


@pytest.mark.slow
def test_glass_sweep_interrupted_in_compiled_code_keeps_its_chunks(tmp_path):
    text = (ROOT / "examples" / "sweep_mc.toml").read_text()
    assert "n = 2000" in text and "t_final = 60.0" in text
    f = tmp_path / "s.toml"
    f.write_text(text.replace("n = 2000", "n = 100").replace("t_final = 60.0", "t_final = 5.0"))
    out = tmp_path / "o"
    args = ["sweep", str(f), "--out", str(out), "--chunk-size", "10", "--no-progress"]
    res = _interrupted(args, when=str(out / "chunks" / "runs-*.parquet"), count=2)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines()[-1].endswith("(rerun to resume)"), res.stderr
    assert "Traceback" not in res.stderr
    kept = sorted((out / "chunks").glob("runs-*.parquet"))
    assert 2 <= len(kept) < 10
    rerun = subprocess.run([sys.executable, "-c", "from glass_guidance.cli import main; main()",
                            *args], capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert f"({100 - 10 * len(kept)} computed now" in rerun.stdout
    assert pd.read_parquet(out / "runs.parquet")["run"].tolist() == list(range(100))
