"""GLASS over MAVLink: the ``glass fly`` bridge, the ``glass sim-vehicle`` test vehicle and
flight-log readers.

Needs the optional extra ``glass-guidance[mavlink]`` (pymavlink, pyulog); importing this
package does not import them, :func:`~glass_guidance.mavlink.link.require_pymavlink` does.

* :mod:`~glass_guidance.mavlink.modes` — PX4 and ArduPilot mode numbers, the setpoint
  ``type_mask``;
* :mod:`~glass_guidance.mavlink.link` — connection, heartbeat, message intervals, signing;
* :mod:`~glass_guidance.mavlink.fly` — the bridge loop with its failsafes and logs;
* :mod:`~glass_guidance.mavlink.sim_vehicle` — a MAVLink *test vehicle* (our planar models
  integrated in real time), not an autopilot;
* :mod:`~glass_guidance.mavlink.logs` — ``.tlog`` and ``.ulg`` readers (NED → our ENU frame).
"""
