"""Ctrl-C (and SIGTERM) that arrives while compiled code runs.

A Numba-compiled function calls back into Python while it boxes its results (its
``_numba_unpickle`` helper runs for every array it returns). Python runs a pending signal
handler there, so a Ctrl-C pressed at that moment raises ``KeyboardInterrupt`` inside the
callback; a function returning several arrays then goes on and hands back a result with that
exception still set, which Python reports as ``SystemError: CPUDispatcher(...) returned a
result with an exception set``, caused by the ``KeyboardInterrupt``. The interrupt can also
be lost (when the first of two arrays is being boxed), and one raised in the process's first
such callback can crash the interpreter.

:func:`interrupts_outside_compiled_code` prevents all of it: while it is active, SIGINT and
SIGTERM are raised only in Python code outside those callbacks. A signal handled inside one is
raised in the Python frame that made the compiled call, at its next line, once the call
has returned whole (a one-shot local trace function on that frame). Every ``glass`` command and
the long-running calls of the Python API (:func:`~glass_guidance.sim.simulate.simulate`,
:func:`~glass_guidance.run.scenario_run.run_scenario`, sweeps, comparisons, the reproduction)
run inside it. For the remaining cases (compiled code called under Python's own handler, or
while a debugger or coverage tool traces the program, when the signal is raised at once),
:func:`interruption` finds the interrupt behind such a ``SystemError``,
:func:`surfaced_interrupts` re-raises it as the ``KeyboardInterrupt`` it is, and
:func:`raise_if_interrupt` keeps a broad ``except Exception`` (one that turns a failure into a
status, a row or a warning) from swallowing it.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

__all__ = ["interruption", "raise_if_interrupt", "surfaced_interrupts",
           "interrupts_outside_compiled_code"]


def interruption(exc: BaseException | None) -> KeyboardInterrupt | None:
    """The ``KeyboardInterrupt`` that ``exc`` is or stands for, else ``None``.

    ``exc`` stands for one when it is a ``SystemError`` whose chain of causes (``__cause__``,
    else ``__context__``), through ``SystemError`` links only, reaches a ``KeyboardInterrupt``
    (its subclasses too, e.g. the CLI's SIGTERM exception, are returned as they are).
    """
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        if not isinstance(exc, SystemError):
            return None
        seen.add(id(exc))
        exc = exc.__cause__ if exc.__cause__ is not None else exc.__context__
    return None


def raise_if_interrupt(exc: BaseException) -> None:
    """Raise the ``KeyboardInterrupt`` behind ``exc`` if there is one; else return.

    The first line of every broad ``except Exception`` handler that reports rather than
    re-raises.
    """
    found = interruption(exc)
    if found is not None:
        raise found from None


@contextmanager
def surfaced_interrupts() -> Iterator[None]:
    """Re-raise a ``SystemError`` that stands for a Ctrl-C as its ``KeyboardInterrupt``;
    every other exception passes unchanged."""
    try:
        yield
    except SystemError as exc:
        raise_if_interrupt(exc)
        raise


def _compiled_code_caller(frame: FrameType | None) -> FrameType | None:
    """The Python frame that made the compiled call whose boxing callback runs ``frame`` (or a
    frame below it); ``None`` when ``frame`` is not inside such a callback."""
    serialize = sys.modules.get("numba.core.serialize")
    code = getattr(getattr(serialize, "_numba_unpickle", None), "__code__", None)
    caller = None
    while code is not None and frame is not None:
        if frame.f_code is code:
            caller = frame.f_back  # the outermost callback's caller
        frame = frame.f_back
    return caller


#: the frame an interrupt waits in ("frame") and what it raises ("raises"); at most one
_pending: dict[str, Any] = {}


def _no_new_frames(frame: FrameType, event: str, arg: Any) -> None:
    """Global trace function while an interrupt waits: trace no new frame."""
    return None


def _disarm() -> type[BaseException] | None:
    """Forget the waiting interrupt (tracing off again); returns what it would have raised."""
    frame = _pending.pop("frame", None)
    raises = _pending.pop("raises", None)
    if frame is not None:
        frame.f_trace = None
    if sys.gettrace() is _no_new_frames:
        sys.settrace(None)
    return raises


def _fire(frame: FrameType, event: str, arg: Any) -> None:
    """The waiting frame's one-shot local trace function: its next line, its return or an
    exception passing through it raises the interrupt."""
    raises = _disarm()
    raise (raises or KeyboardInterrupt)()


def _raise_in(caller: FrameType, exc_type: type[BaseException]) -> None:
    """Raise ``exc_type()`` in ``caller`` at its next line (after the compiled call)."""
    try:
        caller.f_trace = _fire
        sys.settrace(_no_new_frames)  # tracing on, in this thread only
        _pending.update(frame=caller, raises=exc_type)
    except BaseException:  # (another signal's handler raised meanwhile)
        caller.f_trace = None
        _disarm()
        raise


def _waiting_in(frame: FrameType | None) -> bool:
    """Whether an interrupt waits in ``frame`` or one of its callers (else it is stale)."""
    target = _pending.get("frame")
    while target is not None and frame is not None:
        if frame is target:
            return True
        frame = frame.f_back
    return False


def _raising(exc_type: type[BaseException]) -> Callable[[int, FrameType | None], None]:
    def handler(signum: int, frame: FrameType | None) -> None:
        caller = _compiled_code_caller(frame)
        if _pending and caller is not None and _waiting_in(caller):
            # a second signal while the compiled call runs: SIGTERM outranks Ctrl-C
            if issubclass(exc_type, _pending["raises"]):
                _pending["raises"] = exc_type
            return
        _disarm()  # (stale)
        if caller is None or sys.gettrace() is not None:  # (a tracer of someone else's)
            raise exc_type()
        _raise_in(caller, exc_type)

    handler.raises = exc_type  # type: ignore[attr-defined]
    return handler


def _restore(previous: dict[int, Any]) -> None:
    """Put every handler in ``previous`` back, even if a signal handled meanwhile raises."""
    if previous:
        signum, handler = previous.popitem()
        try:
            signal.signal(signum, handler)
        finally:
            _restore(previous)


@contextmanager
def interrupts_outside_compiled_code(
        sigterm: type[BaseException] | None = None) -> Iterator[None]:
    """Raise Ctrl-C (and SIGTERM) only in Python code outside compiled calls.

    Within the block, SIGINT raises ``KeyboardInterrupt`` and, when ``sigterm`` is given,
    SIGTERM raises ``sigterm()``, as Python's default handler does, except that a signal
    handled inside a Numba boxing callback is raised in the frame that made the compiled call,
    at its next line, once the call has returned. Only handlers that raise (Python's default
    SIGINT handler; for SIGTERM the default action, or this module's handler for another
    exception) are replaced: an ignored signal stays ignored, a custom handler (or one
    installed outside Python) stays. Main thread only (elsewhere the block does nothing);
    nested blocks keep the outer handlers; the previous handlers come back on exit, and an
    interrupt still waiting then is raised there. Usable as a decorator.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[int, Any] = {}
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            previous[signal.SIGINT] = signal.signal(signal.SIGINT, _raising(KeyboardInterrupt))
        if sigterm is not None and hasattr(signal, "SIGTERM"):
            current = signal.getsignal(signal.SIGTERM)
            if current == signal.SIG_DFL or (
                    getattr(current, "raises", None) not in (None, sigterm)):
                previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, _raising(sigterm))
        yield
    finally:
        try:
            if previous and _pending:  # (cannot wait past the block: raise it here)
                raises = _disarm()
                raise (raises or KeyboardInterrupt)()
        finally:
            _restore(previous)
