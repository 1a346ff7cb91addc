"""A stateful guidance object for flight stacks and other simulators: state in, setpoint out.

:class:`Guidance` wraps any :class:`~glass_guidance.laws.GuidanceLaw` (it carries the curve)
and turns one measured state (time, position, ground velocity) into a
:class:`~glass_guidance.online.Setpoint`: commanded course and its rate, velocity and
acceleration feed-forward, altitude hold, yaw, the standoff geometry and a status. One update
is one compiled call (:mod:`glass_guidance.online.step`), a few microseconds from Python.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from glass_guidance.core.frames import course_enu_from_ne
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.online.setpoint import Setpoint
from glass_guidance.online.step import (
    LAW_PARAMS,
    MEMORY,
    MEMORY_RESET,
    YAW_CODES,
    pack,
    update_kernel,
)
from glass_guidance.online.wind_estimate import WindEstimator

__all__ = ["Guidance", "YAW_BEHAVIOURS", "FRAMES"]

#: yaw behaviours (after MAVLink ``ORBIT_YAW_BEHAVIOUR``), see :class:`Guidance`
YAW_BEHAVIOURS: tuple[str, ...] = tuple(YAW_CODES)
#: input/output frames
FRAMES: tuple[str, ...] = ("enu", "ned")

_NAN = math.nan
_make = Setpoint._make


def _number(name: str, value: Any, *, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or (v <= 0.0 if positive else v < 0.0):
        raise ValueError(f"{name} must be a finite number {'>' if positive else '>='} 0, "
                         f"got {value!r}")
    return v


def _vector(name: str, value: Any) -> tuple[float, float]:
    try:
        w1, w2 = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers (w_1, w_2) [m/s], got {value!r}") from None
    if not (math.isfinite(w1) and math.isfinite(w2)):
        raise ValueError(f"{name} must be two finite numbers [m/s], got {value!r}")
    return w1, w2


class Guidance:
    """GLASS (or any registered law) as a stateful guidance object.

    Parameters
    ----------
    law : GuidanceLaw
        The guidance law, on its standoff curve.
    frame : {"enu", "ned"}
        Frame of the inputs and of the setpoints. ``"enu"``: the library's math frame (x East,
        y North, z up; angles CCW from East). ``"ned"``: the PX4/ArduPilot local frame (north,
        east, down; angles clockwise from North). Converted at this edge with
        :mod:`glass_guidance.core.frames`.
    speed : float
        Nominal speed V [m/s], > 0 (required): the speed of the velocity setpoint, and the
        speed the law uses while the measured ground speed is at most ``min_speed``.
    min_speed : float
        Ground-speed threshold [m/s], >= 0. Above it the law is evaluated along the measured
        velocity at the measured speed; at or below it (e.g. from hover) as if the vehicle
        flew the commanded course at the nominal speed.
    yaw : str
        Yaw behaviour, one of :data:`YAW_BEHAVIOURS` (after MAVLink ``ORBIT_YAW_BEHAVIOUR``):

        * ``"face-centre"`` — point at the curve centre: yaw = γ + π, yaw rate γ̇;
        * ``"face-curve"`` — look along the curve's inward normal at the LOS point r(γ) (where
          an inspection camera must look; on a circle this is the centre direction):
          yaw = γ + π − atan(r'/r), yaw rate γ̇ (1 − (r r'' − r'²)/(r² + r'²));
        * ``"hold"`` — hold the heading of the first valid update after :meth:`reset` (the
          measured course, or the course setpoint when hovering; or the ``yaw`` given to
          :meth:`reset`), yaw rate 0;
        * ``"tangent"`` — yaw = course setpoint, yaw rate = course rate;
        * ``"uncontrolled"`` — :attr:`Setpoint.yaw_controlled` is False; yaw reports the
          current course (the course setpoint when hovering) and the yaw rate is 0.

        γ̇ is evaluated along the measured velocity.
    altitude : float, optional
        Target altitude z_d [m, positive up, in both frames]. ``None``: no vertical setpoint
        (velocity z = 0, :attr:`Setpoint.altitude` NaN).
    k_z : float
        Altitude-hold gain [1/s], > 0: vertical velocity setpoint ``sat(k_z (z_d − z), vz_max)``
        (0 when the position has no z component).
    vz_max : float
        Vertical speed limit of the altitude hold [m/s], > 0.
    stateful : bool
        Use the law's stateful kernel where it has one (``stateful_kernel``: ArduPilot L1's
        anti-indecision latch); False evaluates the plain, memoryless law.
    wind : None, (w_1, w_2) or "estimate"
        The steady wind the law works in (only for a law that takes one, see
        :meth:`~glass_guidance.laws.GuidanceLaw.wind_slots`: GLASS with its correction on,
        NPFG; any other law raises ``ValueError``). ``None``: the law's own ``wind``. A vector
        [m/s]: a known wind, in :attr:`frame` (ENU (w_x, w_y), NED (w_north, w_east)).
        ``"estimate"``: estimated online from the measurements given to :meth:`update`
        (``heading`` and ``airspeed``) by a :class:`~glass_guidance.online.wind_estimate.
        WindEstimator`; until the first valid measurement the law's own wind is used.
    wind_tau : float
        Time constant τ [s], > 0, of the wind estimate (``wind="estimate"`` only).

    Notes
    -----
    **Wind.** The setpoint's ``course``, ``course_rate``, ``velocity`` and ``acceleration``
    are always the *ground* course and its derivatives (what a multirotor's velocity loop
    tracks; moving, GLASS's ground course does not depend on the wind at all).
    :attr:`Setpoint.heading` and :attr:`Setpoint.heading_rate` are the air-relative heading
    that flies that course in the wind at the measured air speed, and its rate: what a
    fixed-wing (or any vehicle steering its heading through the air mass) should fly. The
    wind in use is :attr:`wind`; :meth:`set_wind` replaces it.

    The first update compiles nothing: the update for a law kernel is compiled once per machine
    (a few seconds; a law kernel defined in a script: once per process) when the first
    :class:`Guidance` for that kernel is built, and a later process loads it from the compile
    cache (:mod:`glass_guidance.core.jit_cache`). The L1 latch
    compares the bearing to the centre with the measured course (no heading input: no
    sideslip assumed). The object holds the state of one vehicle: use one per vehicle (and
    per thread).
    """

    __slots__ = ("law", "frame", "speed", "min_speed", "yaw", "altitude", "k_z", "vz_max",
                 "stateful", "_update", "_block", "_ned", "_wind_slots", "_estimator")

    def __init__(self, law: GuidanceLaw, *, frame: str = "enu", speed: float | None = None,
                 min_speed: float = 0.5, yaw: str = "face-curve", altitude: float | None = None,
                 k_z: float = 1.0, vz_max: float = 2.0, stateful: bool = True,
                 wind: Sequence[float] | str | None = None, wind_tau: float = 5.0) -> None:
        if not isinstance(law, GuidanceLaw):
            raise ValueError(f"law must be a GuidanceLaw instance, got {type(law).__name__}")
        if frame not in FRAMES:
            raise ValueError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}")
        if yaw not in YAW_CODES:
            raise ValueError(f"yaw must be one of {', '.join(YAW_BEHAVIOURS)}, got {yaw!r}")
        if speed is None:
            raise ValueError("speed: the nominal speed V [m/s] is required")
        self.law = law
        self.frame = frame
        self.speed = _number("speed", speed, positive=True)
        self.min_speed = _number("min_speed", min_speed)
        self.yaw = yaw
        if altitude is None:
            self.altitude = None
        else:
            alt = float(altitude)
            if not math.isfinite(alt):
                raise ValueError(f"altitude must be a finite number or None, got {altitude!r}")
            self.altitude = alt
        self.k_z = _number("k_z", k_z, positive=True)
        self.vz_max = _number("vz_max", vz_max, positive=True)
        stateful_kernel = getattr(law, "stateful_kernel", None) if stateful else None
        self.stateful = stateful_kernel is not None
        kernel = stateful_kernel if self.stateful else law.kernel
        self._update, law_id = update_kernel(getattr(kernel, "__func__", kernel),
                                             self.stateful)
        self._ned = frame == "ned"
        self._wind_slots = law.wind_slots()
        self._estimator: WindEstimator | None = None
        if wind is not None and self._wind_slots is None:
            raise ValueError(f"wind: the {law.name} law takes no wind (no wind parameters, or "
                             "its wind correction is off)")
        # configuration, memory and the law's and curve's parameters in one writeable block
        self._block = pack(law.params(), law.curve.params(), ned=self._ned, speed=self.speed,
                           min_speed=self.min_speed, yaw_code=YAW_CODES[yaw],
                           altitude=_NAN if self.altitude is None else self.altitude,
                           k_z=self.k_z, vz_max=self.vz_max, wind_slots=self._wind_slots,
                           rate_native=bool(law.rate_native), law=law_id)
        if isinstance(wind, str):
            if wind != "estimate":
                raise ValueError(f"wind must be None, a vector (w_1, w_2) [m/s] or 'estimate', "
                                 f"got {wind!r}")
            self._estimator = WindEstimator(_number("wind_tau", wind_tau, positive=True))
        elif wind is not None:
            self.set_wind(*_vector("wind", wind))

    @classmethod
    def from_scenario(cls, path: str | Path, *, frame: str = "enu", **options: Any) -> Guidance:
        """Guidance for a scenario file: its law on its curve, the vehicle's nominal speed,
        if the vehicle has one its ``target_altitude``, and with ``[wind] estimate = true``
        ``wind="estimate"`` at the scenario's ``estimate_tau``.

        ``options`` are the other keyword arguments of :class:`Guidance` (they override the
        scenario's speed and altitude). Raises :class:`~glass_guidance.io.scenario.ScenarioError`
        for an invalid file.
        """
        from glass_guidance.io.scenario import load_scenario

        scenario = load_scenario(path)
        scenario.check_fixed("Guidance.from_scenario", moving_ok=False, estimate_ok=True)
        law, vehicle = scenario.build()
        if scenario.estimates_wind(law, vehicle):  # [wind] estimate = true
            options.setdefault("wind", "estimate")
            options.setdefault("wind_tau", float(scenario.wind.estimate_tau))  # type: ignore[union-attr]
        options.setdefault("speed", float(vehicle.speed))
        target = getattr(vehicle, "target_altitude", None)
        options.setdefault("altitude", None if target is None else float(target))
        return cls(law, frame=frame, **options)

    def reset(self, *, yaw: float | None = None) -> None:
        """Forget the state: the law's memory (L1's last ν), the held heading and the last
        course/yaw. ``yaw`` [rad, the frame's convention]: the heading ``"hold"`` keeps
        (default: taken at the next valid update)."""
        hold = _NAN
        if yaw is not None:
            hold = float(yaw)
            if not math.isfinite(hold):
                raise ValueError(f"yaw must be a finite angle [rad], got {yaw!r}")
            if self._ned:
                hold = float(course_enu_from_ne(hold))
        self._block[MEMORY] = (hold, *MEMORY_RESET[1:])
        if self._estimator is not None:  # the air mass is unchanged: keep the estimate
            self._estimator.reset(keep_estimate=True)

    def set_wind(self, w1: float, w2: float) -> None:
        """Use a known steady wind [m/s], in :attr:`frame` (ENU (w_x, w_y), NED (w_north,
        w_east)), from the next update on; it replaces an online estimate (which stops)."""
        if self._wind_slots is None:
            raise ValueError(f"wind: the {self.law.name} law takes no wind (no wind parameters, "
                             "or its wind correction is off)")
        w1, w2 = _vector("wind", (w1, w2))
        self._estimator = None
        self._write_wind(w1, w2)

    def _write_wind(self, w1: float, w2: float) -> None:
        ix, iy = self._wind_slots  # type: ignore[misc]
        wx, wy = (w2, w1) if self._ned else (w1, w2)
        self._block[LAW_PARAMS + ix] = wx
        self._block[LAW_PARAMS + iy] = wy

    @property
    def wind(self) -> tuple[float, float] | None:
        """The wind the law works in [m/s], in :attr:`frame` (ENU (w_x, w_y), NED (w_north,
        w_east)): the known one or the current estimate; ``None`` for a law without wind."""
        if self._wind_slots is None:
            return None
        wx = float(self._block[LAW_PARAMS + self._wind_slots[0]])
        wy = float(self._block[LAW_PARAMS + self._wind_slots[1]])
        return (wy, wx) if self._ned else (wx, wy)

    @property
    def estimating_wind(self) -> bool:
        """True while the wind is estimated online (``wind="estimate"``)."""
        return self._estimator is not None

    def update(self, t: float, position: Sequence[float], velocity: Sequence[float], *,
               heading: float | None = None, airspeed: float | None = None) -> Setpoint:
        """One guidance update.

        Parameters
        ----------
        t : float
            Time [s] (reported back; the laws are time-invariant).
        position : sequence of float
            Position [m], 2 (horizontal) or 3 components, in :attr:`frame`.
        velocity : sequence of float
            Ground velocity [m/s], 2 or 3 components, in :attr:`frame`.
        heading, airspeed : float, optional
            Measured heading ψ [rad, the frame's convention: ENU CCW from East, NED clockwise
            from North] and air speed V_a [m/s, >= 0]: with ``wind="estimate"`` they and the
            ground velocity update the wind estimate, which this update's command already uses
            (ignored otherwise). A missing, non-numeric or non-finite value, or a negative air
            speed, skips the estimate update (never raises, never changes the estimate).

        Returns
        -------
        Setpoint
            Never raises for a bad state: NaN/inf inputs, the curve centre or an undefined law
            give a status other than ``"ok"`` and a finite fallback command.
        """
        try:
            if len(position) == 3:
                p0, p1, p2 = position
                has_z = True
            else:
                p0, p1 = position
                p2 = 0.0
                has_z = False
            if len(velocity) == 3:
                v0, v1, v2 = velocity
            else:
                v0, v1 = velocity
                v2 = 0.0
        except ValueError:
            raise ValueError("position and velocity must have 2 or 3 components, got "
                             f"{len(position)} and {len(velocity)}") from None
        if self._estimator is not None and heading is not None and airspeed is not None:
            self._estimate(t, v0, v1, heading, airspeed)
        return _make(self._update(self._block, t, p0, p1, p2, v0, v1, v2, has_z))

    def _estimate(self, t: Any, v0: Any, v1: Any, heading: Any, airspeed: Any) -> None:
        """Feed one measurement to the wind estimate and write it into the law's wind."""
        try:
            t, v0, v1, psi, va = float(t), float(v0), float(v1), float(heading), float(airspeed)
        except (TypeError, ValueError):
            return
        if not math.isfinite(psi):
            return
        if self._ned:  # to the math frame
            v0, v1 = v1, v0
            psi = 0.5 * math.pi - psi
        est = self._estimator
        w = est.update(t, (v0, v1), psi, va)  # type: ignore[union-attr]
        if est.ready:  # type: ignore[union-attr]
            ix, iy = self._wind_slots  # type: ignore[misc]
            self._block[LAW_PARAMS + ix] = w[0]
            self._block[LAW_PARAMS + iy] = w[1]

    @property
    def law_state(self) -> float:
        """The stateful law's memory (L1: the last ν [rad]; 0.0 after a reset)."""
        return float(self._block[MEMORY][3])

    def __repr__(self) -> str:
        alt = "None" if self.altitude is None else f"{self.altitude:g}"
        wind = ("'estimate'" if self._estimator is not None else
                "None" if self.wind is None else f"({self.wind[0]:g}, {self.wind[1]:g})")
        return (f"Guidance({self.law.name}, frame={self.frame!r}, speed={self.speed:g}, "
                f"min_speed={self.min_speed:g}, yaw={self.yaw!r}, altitude={alt}, "
                f"wind={wind})")
