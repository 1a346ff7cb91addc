"""RotorPy quadrotor as a vehicle model: the declaration only (no RotorPy import here).

RotorPy (PyPI ``rotorpy``, an optional extra: ``pip install "glass-guidance[rotorpy]"``) is an
independent 6-DOF multirotor simulator. This vehicle is flown by RotorPy's own main loop, not by
the compiled integrator (``external = True``); the flight lives in
:func:`glass_guidance.sim.rotorpy_flight.fly_rotorpy`. This module only declares the parameters,
so the package imports and validates scenarios without RotorPy installed.

What the flags mean in RotorPy terms:

* ``airframe`` picks RotorPy's parameter set (``rotorpy.vehicles.hummingbird_params`` or
  ``crazyflie_params``); its ``SE3Control`` gains are RotorPy's defaults for that set.
* ``drag`` is RotorPy's ``Multirotor(aero=...)`` switch. With ``aero=True`` RotorPy applies its
  whole lumped aerodynamic model: rotor drag (the H-force, ``k_d``, and induced inflow ``k_z``)
  at each hub, parasitic frame drag (``c_Dx, c_Dy, c_Dz``), flapping moment and translational
  lift (``k_h``). With ``aero=False`` the body feels rotor thrust and torque only. The switch is
  used rather than zeroing coefficients because it is RotorPy's documented knob and keeps the
  airframe's identified coefficients untouched; rotor drag is by far the largest of these terms
  at a few m/s (Hummingbird at 3 m/s: about 0.67 N of H-force against 0.05 N of frame drag).
* ``wind`` is RotorPy's ``ConstantWind`` [m/s, world frame]. RotorPy applies wind only through
  the aerodynamic terms, so a non-zero wind with ``drag = false`` would have no effect at all;
  that combination is rejected.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from glass_guidance.core.plugin import check_params, param
from glass_guidance.vehicles.base import VEHICLES, Vehicle

__all__ = ["RotorPy", "ROTORPY_INSTALL_HINT"]

#: the one-line message for a RotorPy flight without the optional extra installed
ROTORPY_INSTALL_HINT = ('vehicle.model = "rotorpy" needs the optional extra: '
                        'pip install "glass-guidance[rotorpy]"')

#: RotorPy aborts a flight when any world velocity component exceeds this [m/s]
ROTORPY_OVER_SPEED = 20.0


@VEHICLES.register
@dataclass(frozen=True)
class RotorPy(Vehicle):
    """A RotorPy multirotor flown by GLASS setpoints through RotorPy's ``SE3Control``.

    Parameters
    ----------
    airframe : {"hummingbird", "crazyflie"}
        RotorPy parameter set (AscTec Hummingbird, 0.5 kg; Crazyflie 2.0, 30 g).
    speed : float
        Nominal ground speed V [m/s] of the velocity setpoint, > 0 and below RotorPy's
        20 m/s over-speed abort.
    target_altitude : float
        Altitude setpoint z_d [m] (z up).
    drag : bool
        RotorPy's aerodynamic model on (``Multirotor(aero=True)``: rotor drag, frame drag,
        translational lift) or off (thrust and torque only). See the module docstring.
    wind : tuple of 3 floats
        Constant wind (w_x, w_y, w_z) [m/s] in the world frame (x East, y North, z up); it acts
        through drag only, so it needs ``drag = True``.
    rate_hz : float
        Control rate [Hz]: guidance and ``SE3Control`` run at this rate and the command is held
        in between; it is also RotorPy's simulation step ``t_step = 1 / rate_hz``.
    """

    airframe: str = param("hummingbird", choices=("hummingbird", "crazyflie"),
                          doc="RotorPy airframe parameter set")
    speed: float = param(3.0, unit="m/s", gt=0.0, lt=ROTORPY_OVER_SPEED,
                         doc="nominal ground speed of the velocity setpoint")
    target_altitude: float = param(2.0, unit="m", doc="altitude setpoint (z up)")
    drag: bool = param(False, doc="RotorPy aerodynamics (rotor drag, frame drag, "
                                  "translational lift) on or off")
    wind: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit="m/s", length=3,
                                             doc="constant wind (x East, y North, z up)")
    rate_hz: float = param(100.0, unit="Hz", gt=0.0, doc="control rate (RotorPy step)")

    name: ClassVar[str] = "rotorpy"
    #: flown by RotorPy's own loop, not by the compiled integrator
    external: ClassVar[bool] = True
    #: a start position is [x, y, z]
    position_dim: ClassVar[int] = 3
    #: lower bound of the ground speed the guidance trusts as a course measurement [m/s]
    min_speed: ClassVar[float] = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.drag, bool):
            raise ValueError(f"drag must be true or false, got {self.drag!r}")
        check_params(self)
        if not self.drag and any(w != 0.0 for w in self.wind):
            raise ValueError("wind: RotorPy applies wind only through its aerodynamic drag; "
                             "set drag = true, or wind = [0, 0, 0]")
        if self.speed + max(abs(w) for w in self.wind) >= ROTORPY_OVER_SPEED:
            raise ValueError(f"speed: speed + |wind| must stay below RotorPy's "
                             f"{ROTORPY_OVER_SPEED:g} m/s over-speed abort, got "
                             f"{self.speed!r} m/s with wind {list(self.wind)!r}")

    def params(self) -> Any:
        """Not available: RotorPy vehicles are not flown by the compiled integrator."""
        raise TypeError("the rotorpy vehicle is flown by RotorPy "
                        "(glass_guidance.sim.rotorpy_flight.fly_rotorpy), not by simulate()")

    def default_dt(self) -> float:
        """RotorPy's step ``1 / rate_hz`` [s]."""
        return 1.0 / float(self.rate_hz)

    def describe(self) -> dict[str, Any]:
        """Parameters as a plain dict."""
        return {"model": self.name, "airframe": self.airframe, "speed": float(self.speed),
                "target_altitude": float(self.target_altitude), "drag": bool(self.drag),
                "wind": [float(w) for w in self.wind], "rate_hz": float(self.rate_hz)}
