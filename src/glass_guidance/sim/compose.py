"""A vehicle's right-hand side composed from its controller and its plant (the two stay apart).

A vehicle may declare its dynamics as one fused kernel (``Vehicle.rhs_kernel``) or, as flight
software is built, as two compiled kernels (``Vehicle.controller_kernel`` and
``Vehicle.plant_kernel``)::

    controller(vp, t, s, u, sdot, aux) -> (turn_rate, flag, act)
    plant(vp, t, s, act, sdot, aux) -> lost

The controller maps the guidance input ``u`` and the state ``s`` to an actuator command ``act``
(a tuple of floats whose layout the vehicle documents) and writes the derivatives of its own
states (and its auxiliary outputs); the plant integrates the command: it writes the derivatives
of the physical states (and its auxiliary outputs) and returns −1.0 when the vehicle is lost
(e.g. turned over), else 0.0. Neither reads what the other writes in ``sdot``. The composition
has the simulator's ``rhs`` signature (:mod:`glass_guidance.vehicles.base`), so the integrator
never knows whether a vehicle was fused or composed.
"""

from __future__ import annotations

import functools
from typing import Any

import numba as nb

__all__ = ["composed_rhs", "vehicle_rhs", "COMPOSE_SOURCE"]


#: the composition, as source (one text for the in-memory closure here and for the cached
#: integrators of :mod:`glass_guidance.sim.integrator`); binds ``CTRL`` and ``PLANT``
COMPOSE_SOURCE = """
@nb.njit(cache=False)
def rhs(vp, t, s, u, sdot, aux):
    turn_rate, flag, act = CTRL(vp, t, s, u, sdot, aux)
    lost = PLANT(vp, t, s, act, sdot, aux)
    if lost < 0.0:
        return turn_rate, lost
    return turn_rate, flag
"""


@functools.cache
def composed_rhs(controller: Any, plant: Any) -> Any:
    """The compiled ``rhs(vp, t, s, u, sdot, aux) -> (turn_rate, flag)`` of controller + plant.

    ``flag`` is the controller's (1.0: a rate limit is active), or the plant's −1.0 when the
    vehicle is lost. The two kernels are compile-time constants of the result, so whatever
    calls it compiles them in; built once per pair and process (``functools.cache``).
    """
    namespace: dict[str, Any] = {"nb": nb, "CTRL": controller, "PLANT": plant}
    exec(compile(COMPOSE_SOURCE, "<glass_guidance composed rhs>", "exec"), namespace)  # noqa: S102
    return namespace["rhs"]


def vehicle_rhs(vehicle_type: Any) -> Any:
    """The ``rhs`` kernel the simulator integrates for ``vehicle_type``.

    The composition of ``controller_kernel`` and ``plant_kernel`` when the vehicle declares
    them, else its fused ``rhs_kernel``.
    """
    ctrl = getattr(vehicle_type, "controller_kernel", None)
    plant = getattr(vehicle_type, "plant_kernel", None)
    if ctrl is None and plant is None:
        return vehicle_type.rhs_kernel
    if ctrl is None or plant is None:
        raise TypeError(f"{vehicle_type.__name__} declares only one of controller_kernel and "
                        "plant_kernel")
    # a Dispatcher read through an instance is a bound method: key the cache on the function
    return composed_rhs(getattr(ctrl, "__func__", ctrl), getattr(plant, "__func__", plant))
