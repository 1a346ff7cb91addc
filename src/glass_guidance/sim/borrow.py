"""Reference-count-free array views for the compiled hot loop.

Numba reference-counts every array that crosses a call between compiled functions: an atomic
increment and decrement per array argument, per call, that its pruning pass cannot remove across
the law → vehicle → geometry call chain. In the integrator that is a dozen atomic operations per
Runge–Kutta stage, measured at about half of a course-loop run's time (``perf``: ``NRT_incref`` /
``NRT_decref``). A *borrowed* view has a null memory-info pointer, so those operations reduce to a
null test. It does not keep its buffer alive: it is valid only while the array it was taken
from is alive, which the integrator's ``run_batch``
(:func:`glass_guidance.sim.integrator.batch_kernel`) guarantees by holding every source array for
the whole batch.
"""

from __future__ import annotations

from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["borrowed"]


@intrinsic
def borrowed(typingctx, arr):  # pragma: no cover - compiled
    """Return a view of ``arr`` (same type, data, shape, strides) that is not reference-counted.

    Valid only while ``arr`` itself is alive; use it for arguments of hot compiled calls.
    """

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        for field in ("data", "shape", "strides", "itemsize", "nitems"):
            setattr(dst, field, getattr(src, field))
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        return dst._getvalue()

    return arr(arr), codegen
