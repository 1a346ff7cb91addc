"""The compiled scalar update behind :class:`~glass_guidance.online.Guidance`.

:func:`update_kernel` builds, once per machine for every built-in law (the template
:mod:`glass_guidance.online.update_template`, cached like the integrators), one Numba function
that does a whole guidance update on plain floats: frame conversion, input checks, the speed
threshold, the law (its kernel inlined), the setpoints (velocity, feed-forward, altitude hold,
yaw) and the status. It takes one packed float64 block (:func:`pack`) and the measured state as
positional floats, and returns the setpoint as a flat tuple in
:class:`~glass_guidance.online.Setpoint`'s field order. The block holds, at the offsets named
below, the configuration, the guidance memory (updated in place) and the law's and the
curve's packed parameters::

    [ned, speed, min_speed, yaw_code, altitude, k_z, vz_max, n_lp,     configuration
     wind_x_slot, wind_y_slot, rate_native, law,                      the law's wind, index
     hold_yaw, last_course, last_yaw, law_state,                      memory (ENU, rad)
     lp..., cp...]                                                    law, curve

``law`` is the law's index in the table the update was compiled with (one compiled update
serves every built-in law, as the integrators do: :mod:`glass_guidance.laws.dispatch`).
``hold_yaw`` is NaN until the first valid update, ``law_state`` the stateful law's state
(L1: the last ν; 0.0 after a reset). One array and eight scalars keep the Python-side call
cheap: the dispatcher's cost grows with every argument it must type. ``wind_*_slot`` are the
indices in ``lp`` of the wind (w_x, w_y) the law works in
(:meth:`~glass_guidance.laws.GuidanceLaw.wind_slots`; −1: the law takes no wind); writing those
two entries changes the wind of the next update.

**In a wind** (w ≠ 0 in the slots) a law's kernel returns, for a course law and for any law
from hover (ideal kinematics), the *heading* ψ_d through the air mass that flies its ground
course, and its rate; a rate law moving returns the current ground course and the *heading*
rate. The update turns that back into the ground course, which is what the setpoint's course
and velocity hold: with V_a the air speed (|v − w| moving, the nominal speed from hover),
ψ the heading (the kernel's, or for a moving rate law the current one, atan2(v − w))

    g = V_a (cos ψ, sin ψ) + w,   χ = atan2(g),   χ̇ = V_a ψ̇ cos(ψ − χ) / |g|

and the heading and its rate go to ``heading``/``heading_rate`` (without a wind they equal the
course and its rate). From hover a course law is given the ground speed along the current
course at which the air speed is the nominal speed, so its wind triangle uses V_a = V.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.specialise import specialise
from glass_guidance.laws.base import LAWS
from glass_guidance.laws.dispatch import law_dispatch, law_index, law_table

__all__ = ["update_kernel", "pack", "UPDATE_SIGNATURE", "YAW_CODES", "CENTRE_RANGE", "MEMORY",
           "MEMORY_RESET", "LAW_PARAMS"]

#: yaw behaviour names -> codes of the compiled update
YAW_CODES: dict[str, int] = {"face-centre": 0, "face-curve": 1, "hold": 2, "tangent": 3,
                             "uncontrolled": 4}
_FACE_CENTRE, _FACE_CURVE, _HOLD, _TANGENT, _UNCONTROLLED = range(5)

#: range from the curve centre [m] below which the status is ``at-centre``
CENTRE_RANGE = 1e-6

# offsets in the packed block
_NED, _SPEED, _MIN_SPEED, _YAW, _ALT, _KZ, _VZMAX, _NLP = range(8)
_WIND_X, _WIND_Y, _RATE_NATIVE, _LAW = range(8, 12)
_HOLD_YAW, _LAST_COURSE, _LAST_YAW, _LAW_STATE = range(12, 16)
_LP = 16
#: offset of the law's packed parameters ``lp`` in the block
LAW_PARAMS = _LP
#: slice of the memory in the packed block, and its value after a reset
MEMORY = slice(_HOLD_YAW, _LP)
MEMORY_RESET = (math.nan, 0.0, math.nan, 0.0)

_TEMPLATE = Path(__file__).with_name("update_template.py")

_f8 = nb.float64
#: (block, t, p0, p1, p2, v0, v1, v2, has_z): Python ints passed for floats are converted by
#: the dispatcher, and no other specialisation is ever compiled
UPDATE_SIGNATURE = (nb.float64[::1], _f8, _f8, _f8, _f8, _f8, _f8, _f8, nb.boolean)


def pack(lp: NDArray[np.float64], cp: NDArray[np.float64], *, ned: bool, speed: float,
         min_speed: float, yaw_code: int, altitude: float, k_z: float, vz_max: float,
         wind_slots: tuple[int, int] | None = None, rate_native: bool = False, law: int = 0
         ) -> NDArray[np.float64]:
    """The packed block of the compiled update (see the module docstring), memory reset.

    ``wind_slots``: indices in ``lp`` of the law's wind (w_x, w_y), None for a law without
    one; ``rate_native``: the law returns the current course and a turn rate; ``law``: its
    index in the update's table (what :func:`update_kernel` returns with the update)."""
    wx, wy = (-1, -1) if wind_slots is None else wind_slots
    head = [1.0 if ned else 0.0, speed, min_speed, float(yaw_code), altitude, k_z, vz_max,
            float(len(lp)), float(wx), float(wy), 1.0 if rate_native else 0.0, float(law),
            *MEMORY_RESET]
    return np.ascontiguousarray(np.concatenate([head, lp, cp]), dtype=np.float64)


@functools.cache
def update_kernel(law_kernel: Any, stateful: bool) -> tuple[Any, int]:
    """The compiled update that serves ``law_kernel`` (a Numba dispatcher; bound methods
    unwrapped), and the law's index in it (the block's ``law`` entry, :func:`pack`).

    ``stateful``: ``law_kernel`` has the stateful signature
    ``(lp, cp, x, y, chi, speed, ideal, state) -> (chi_d, rate, state)`` (e.g.
    :func:`~glass_guidance.laws.l1_loiter.l1_loiter_latched_kernel`); otherwise the law
    kernel's ``(lp, cp, x, y, chi, speed, ideal) -> (chi_d, rate)`` and the state passes
    through. A built-in kernel is served by an update bound to every built-in law
    (:mod:`glass_guidance.laws.dispatch`; the index read at run time), the simulator's table
    of them where the kernel is in it; any other kernel by an update bound to it alone (index
    0). The template :mod:`glass_guidance.online.update_template` is bound with
    :func:`~glass_guidance.core.specialise.specialise`: the kernels are compile-time constants
    there and are inlined. Compiled for :data:`UPDATE_SIGNATURE` once per machine when every
    kernel is the package's own (a later process loads it from the compile cache, as the
    integrators are), else once per process (a kernel defined in a script).
    """
    law_kernel = getattr(law_kernel, "__func__", law_kernel)
    # the simulator's table first (every law's stateful kernel where it has one, so GLASS and
    # the latched L1 share an update), then every law's own kernel (the unlatched L1)
    for memory in (True, False):
        table = law_table(LAWS, memory)
        index = law_index(table, law_kernel)
        if index >= 0 and table[index][1] == stateful:
            return _update(table), index
    return _update(((law_kernel, stateful),)), 0


@functools.cache
def _update(table: Any) -> Any:
    # the compiled update of one law table (every law's entry with the stateful signature)
    update = specialise(_TEMPLATE, {"LAW_ID": law_dispatch(table)})["update"]
    update.compile(UPDATE_SIGNATURE)
    update.disable_compile()
    return update
