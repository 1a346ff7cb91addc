"""``glass sim-vehicle``: a MAVLink test vehicle (our planar models in real time), not an
autopilot."""

from __future__ import annotations

from pathlib import Path

import click

from glass_guidance.cli.errors import user_errors

__all__ = ["sim_vehicle"]


@click.command("sim-vehicle")
@click.option("--listen", "listen", default="udpin:127.0.0.1:14540", show_default=True,
              help="pymavlink URL the test vehicle serves on (loopback unless told otherwise).")
@click.option("--scenario", "scenario", type=click.Path(path_type=Path, dir_okay=False),
              required=True, help="Scenario TOML: the vehicle model and its parameters, the "
              "start position and course (library frame: x East, y North about the local NED "
              "origin).")
@click.option("--model", type=click.Choice(["kinematic", "course-loop", "os4", "rotorpy"]),
              default=None, help="Fly this model instead of the scenario's (its defaults, the "
              "scenario's speed). kinematic, course-loop and os4 are supported.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default="px4",
              show_default=True, help="Whose modes and HEARTBEAT to emulate.")
@click.option("--speedup", type=float, default=1.0, show_default=True,
              help="Simulated seconds per wall second.")
@click.option("--altitude", type=float, default=10.0, show_default=True,
              help="Start altitude [m, up].")
@click.option("--duration", type=float, default=None,
              help="Stop after this many wall seconds (default: run until Ctrl-C).")
@click.option("--setpoint-timeout", type=float, default=0.5, show_default=True,
              help="Hold when setpoints stop for this long [s] in the guided mode.")
@click.option("--signing-key", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="MAVLink 2 signing key file (32 bytes, 64 hex digits or a passphrase): sign "
              "everything sent, ignore anything not signed with it.")
@click.option("--events", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="Write one JSON line per event (mode changes, downlink cut, end).")
@click.option("--landed", is_flag=True, help="Start disarmed on the ground (altitude 0): "
              "`glass fly --arm-takeoff ALT` arms it and climbs.")
@click.option("--refuse-mode", is_flag=True, help="Fault injection: deny the guided mode.")
@click.option("--stop-telemetry-after", type=float, default=None,
              help="Fault injection: stop sending after this many seconds in the guided mode.")
@click.option("--takeover-after", type=float, default=None,
              help="Fault injection: a 'pilot' leaves the guided mode after this many seconds.")
def sim_vehicle(listen: str, scenario: Path, model: str | None, autopilot: str, speedup: float,
                altitude: float, duration: float | None, setpoint_timeout: float,
                signing_key: Path | None, events: Path | None, landed: bool, refuse_mode: bool,
                stop_telemetry_after: float | None, takeover_after: float | None) -> None:
    """A MAVLink TEST VEHICLE for trying `glass fly` without an autopilot (not an autopilot).

    Integrates the scenario's vehicle (kinematic, course-loop or os4) in real time and
    answers as PX4 (OFFBOARD / AUTO_LOITER) or ArduPilot Copter (GUIDED / LOITER) would:
    HEARTBEAT, LOCAL_POSITION_NED, ATTITUDE, COMMAND_ACK, DO_SET_MODE, SET_MESSAGE_INTERVAL,
    and velocity + acceleration setpoints obeying type_mask. It starts in the hold mode,
    stopped at the scenario's start, and holds again when setpoints stop for
    --setpoint-timeout seconds. The planar models fly at their constant speed. Link timings
    (setpoint timeout, telemetry rates) are wall-clock: with --speedup N give `glass fly`
    --rate N times higher for the same setpoints per simulated second.
    """
    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.mavlink.link import load_signing_key, open_link, require_pymavlink
    from glass_guidance.mavlink.sim_vehicle import SUPPORTED_MODELS, SimVehicle, open_events
    from glass_guidance.vehicles.base import VEHICLES

    with user_errors():
        require_pymavlink()
        scn = load_scenario(scenario)
        scn.check_fixed("glass sim-vehicle", moving_ok=False)
        law, vehicle = scn.build()
        if model is not None and model != vehicle.name:
            if model not in SUPPORTED_MODELS:
                raise ValueError(f"--model {model}: the test vehicle flies "
                                 f"{', '.join(SUPPORTED_MODELS)} only")
            vehicle = VEHICLES[model](speed=vehicle.speed)
        pos, course = scn.start()
        if course is None:  # as glass run: the law's course command at the start
            from glass_guidance.online import Guidance

            start = (float(pos[0]), float(pos[1]))
            course = Guidance(law, speed=vehicle.speed).update(0.0, start, (0.0, 0.0)).course
        key = None if signing_key is None else load_signing_key(signing_key)
        link = open_link(listen, source_system=1, source_component=1, signing_key=key)
        ev = open_events(events)
        try:
            sim = SimVehicle(link, vehicle, pos, course, altitude=altitude, autopilot=autopilot,
                             speedup=speedup, setpoint_timeout=setpoint_timeout,
                             refuse_mode=refuse_mode, stop_telemetry_after=stop_telemetry_after,
                             takeover_after=takeover_after, events=ev, landed=landed,
                             curve=law.curve)
        except ValueError:
            link.close()
            raise
    click.echo(f"glass sim-vehicle: TEST VEHICLE ({vehicle.name}, {autopilot} modes) on "
               f"{listen}, in {sim.mode.name}", err=True)
    try:
        sim.run(duration)
    except KeyboardInterrupt:
        pass
    finally:
        link.close()
        if ev is not None:
            ev.close()
