"""Online guidance: a stateful object that turns a measured state into flight-stack setpoints.

``Guidance(law, speed=V).update(t, position, velocity) -> Setpoint``; see
:class:`~glass_guidance.online.guidance.Guidance`.
"""

from glass_guidance.online.guidance import FRAMES, YAW_BEHAVIOURS, Guidance
from glass_guidance.online.setpoint import STATUSES, Setpoint

__all__ = ["Guidance", "Setpoint", "YAW_BEHAVIOURS", "FRAMES", "STATUSES"]
