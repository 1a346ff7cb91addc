"""The setpoint a :class:`~glass_guidance.online.Guidance` update returns, and its status codes.

A :class:`Setpoint` is an immutable named tuple of plain Python floats (plus a bool and an int
status code), built straight from the tuple the compiled update returns, so constructing it
costs a fraction of a microsecond.
"""

from __future__ import annotations

from typing import Any, NamedTuple

__all__ = ["Setpoint", "STATUSES", "STATUS_OK", "STATUS_INFEASIBLE", "STATUS_AT_CENTRE",
           "STATUS_INVALID_INPUT"]

STATUS_OK = 0
STATUS_INFEASIBLE = 1
STATUS_AT_CENTRE = 2
STATUS_INVALID_INPUT = 3
#: status names by code
STATUSES: tuple[str, ...] = ("ok", "infeasible", "at-centre", "invalid-input")


class Setpoint(NamedTuple):
    """One guidance setpoint, in the frame of the :class:`~glass_guidance.online.Guidance`.

    ``"enu"``: x East, y North, z up, angles counter-clockwise from +x (East), turn rates
    CCW-positive. ``"ned"``: north, east, down, angles clockwise from North (PX4/ArduPilot yaw
    convention), turn rates clockwise-positive.

    Attributes
    ----------
    t : float
        Time of the update [s] (as given).
    course : float
        Commanded ground course χ_d [rad] in [-π, π) (in a wind too; see ``heading``).
        Rate-native laws (L1, NPFG): the current ground course (from hover: the law's course
        along the orbit tangent).
    course_rate : float
        χ̇_d [rad/s] along the current motion (rate-native laws: the commanded turn rate ω_cmd).
    velocity : tuple of float
        Velocity setpoint [m/s]: nominal speed V along ``course`` horizontally; vertical part
        ``sat(k_z (altitude − z), vz_max)`` (0 without a target altitude or without a measured
        z). ENU (vx, vy, vz) or NED (vn, ve, vd).
    acceleration : tuple of float
        Feed-forward [m/s²]: V·``course_rate`` along the left normal of ``course`` (the time
        derivative of the horizontal velocity setpoint); vertical part 0.
    altitude : float
        Target altitude [m, positive up, in both frames; NED down = −altitude]; NaN when the
        guidance has no target altitude.
    yaw : float
        Yaw setpoint [rad] in [-π, π), frame convention as ``course``.
    yaw_rate : float
        Yaw-rate feed-forward [rad/s].
    yaw_controlled : bool
        False for the ``"uncontrolled"`` yaw behaviour: ``yaw`` is then only the current course
        (informative) and a flight stack should leave the yaw free.
    error : float
        Standoff error e = d − r(γ) [m], positive outside the curve.
    gamma : float
        LOS angle γ [rad]: the direction from the curve centre to the vehicle (ENU: CCW from
        East; NED: bearing, clockwise from North).
    range : float
        Distance d from the curve centre [m].
    speed_used : float
        Ground speed the law was evaluated with [m/s]: the measured one above ``min_speed``,
        else the nominal speed.
    status_code : int
        Index into :data:`STATUSES`; :attr:`status` is its name.
    heading : float
        Air-relative heading [rad], frame convention as ``course``: the direction of the air
        velocity that flies ``course`` in the guidance's wind (the wind triangle at the measured
        air speed; for a rate law, the current heading). Equal to ``course`` without a wind.
        ``course``/``velocity`` are the *ground* course and velocity a multirotor's velocity loop
        tracks; a fixed-wing flies ``heading`` at its air speed.
    heading_rate : float
        ψ̇_d [rad/s], turn-rate convention as ``course_rate`` (rate laws: the commanded turn rate
        through the air mass); equal to ``course_rate`` without a wind.

    Notes
    -----
    Status ``"ok"``: every field is finite (``altitude`` NaN only without a target). Otherwise
    the command fields (course, rates, velocity, acceleration, yaw) still hold a finite
    fallback and never NaN: ``"infeasible"`` (the law is undefined here, e.g. the arcsine law
    beyond its bound) and ``"at-centre"`` (range below 1 µm: the LOS angle is undefined) hold
    the current course (the last course setpoint when hovering) at the nominal speed with zero
    course rate, acceleration and yaw rate, and keep the last yaw; ``"invalid-input"``
    (NaN/inf in the time, position or velocity) commands zero velocity and acceleration and keeps
    the last course and yaw, and its geometry fields (error, gamma, range) and ``speed_used``
    are NaN.
    """

    t: float
    course: float
    course_rate: float
    velocity: tuple[float, float, float]
    acceleration: tuple[float, float, float]
    altitude: float
    yaw: float
    yaw_rate: float
    yaw_controlled: bool
    error: float
    gamma: float
    range: float
    speed_used: float
    status_code: int
    heading: float
    heading_rate: float

    @property
    def status(self) -> str:
        """``"ok"``, ``"infeasible"``, ``"at-centre"`` or ``"invalid-input"``."""
        return STATUSES[self.status_code]

    @property
    def ok(self) -> bool:
        """True when the status is ``"ok"``."""
        return self.status_code == STATUS_OK

    def as_dict(self) -> dict[str, Any]:
        """The fields as a dict, with the status name (``"status"``) instead of its code."""
        out: dict[str, Any] = dict(zip(self._fields, self, strict=True))
        out["status"] = STATUSES[int(out.pop("status_code"))]
        return out
