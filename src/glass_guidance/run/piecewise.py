"""Flights that change along the way, flown piece by piece: legs, a centre track, a wind estimate.

A scenario with ``[[leg]]`` tables, a ``[curve] track`` or ``[wind] estimate = true``
(:mod:`glass_guidance.io.mission`) is cut at every leg boundary, every vertex of the track and
every ``estimate_dt`` of the wind estimate. Each piece is one run of the compiled simulator
(:func:`~glass_guidance.sim.simulate.simulate_packed`) with that piece's law and vehicle
parameters, started from the full state the previous piece ended in, so nothing of the
vehicle's state is lost at a boundary. Each piece takes whole steps of at most ``dt`` ending on
its boundaries, and its position noise continues the stream of the pieces before it
(:func:`~glass_guidance.sim.noise.seed_at_step`): a flight cut into pieces whose parameters do
not change, at boundaries on the step grid, is the flight in one piece (to the last bit when
the step is a binary fraction such as 1/64 s, so that every piece's step and times are exact;
otherwise within the rounding of the step). A stateful law's memory (ArduPilot L1's latch)
restarts at each piece.

The flight is flown in the frame of the curve's centre (the curve stays put; a moving centre is
a wind −v_c on the vehicle and the law, piece by piece); the time series gives the world
positions too (``x_world, y_world``) when the centre moves. Its summary is that of the whole
flight from its samples (every integration step), by
:func:`~glass_guidance.analysis.trajectory.evaluate_trajectory`, the definitions of a single
run's summary; ``legs`` adds one entry per leg with its own metrics (times from the leg's
start), the vehicle's auxiliary metrics and its altitude range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from glass_guidance.analysis.trajectory import evaluate_trajectory
from glass_guidance.io.mission import LEG_SECTIONS
from glass_guidance.io.scenario import Scenario
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.online.wind_estimate import WindEstimator
from glass_guidance.sim.noise import noise_samples, seed_at_step
from glass_guidance.sim.result import AuxStat, SimInfo, series_frame
from glass_guidance.sim.simulate import aux_metric_columns, initial_states, simulate_packed
from glass_guidance.vehicles.base import Vehicle

__all__ = ["Piece", "plan_pieces", "fly_piecewise", "PiecewiseFlight", "flight_metrics",
           "leg_summaries", "timeseries"]

_TOL = 1e-9


@dataclass(frozen=True)
class Piece:
    """One piece of a flight: times [s], its leg and its track segment."""

    t0: float
    t1: float
    leg: int
    segment: int


def plan_pieces(scenario: Scenario, estimate: bool) -> list[Piece]:
    """Cut ``[0, run.t_final]`` at the legs' ends, the track's vertices and, with a wind
    estimate, every ``estimate_dt``."""
    t_end = scenario.run.t_final
    cuts = [0.0, t_end]
    ends = np.cumsum([leg.duration for leg in scenario.legs]) if scenario.legs else np.array([])
    cuts += ends.tolist()
    if scenario.track is not None:
        cuts += scenario.track.t.tolist()
    if estimate:
        assert scenario.wind is not None
        step = scenario.wind.estimate_dt
        cuts += (np.arange(1, int(math.floor(t_end / step)) + 1) * step).tolist()
    grid = np.unique(np.clip(np.asarray(cuts, dtype=float), 0.0, t_end))
    grid = grid[np.concatenate([[True], np.diff(grid) > _TOL * max(1.0, t_end)])]
    grid[-1] = t_end
    pieces = []
    for a, b in zip(grid[:-1], grid[1:], strict=True):
        leg = int(np.searchsorted(ends, a + _TOL, side="right")) if ends.size else 0
        seg = scenario.track.segment(a + _TOL) if scenario.track is not None else 0
        pieces.append(Piece(float(a), float(b), min(leg, max(len(scenario.legs) - 1, 0)), seg))
    return pieces


@dataclass
class PiecewiseFlight:
    """The samples of a flight flown in pieces (every integration step) and how it ended.

    ``channels`` are the simulator's recorded channels (``x, y, chi, ..., state_<name>``,
    auxiliary outputs) in the frame of the curve's centre; ``t`` [s]; ``leg`` the leg of each
    sample; ``centre`` the centre's displacement since t = 0 [m] (zeros for a fixed centre);
    ``wind_estimate`` the wind the law held [m/s] (NaN without an estimate); ``status`` the
    first piece status other than ``ok`` (else ``ok``); ``dt`` the largest step used.
    """

    t: NDArray[np.float64]
    records: NDArray[np.float64]
    channels: tuple[str, ...]
    leg: NDArray[np.int64]
    #: the integration step each sample ends (0 for the start)
    step: NDArray[np.int64]
    centre: NDArray[np.float64]
    wind_estimate: NDArray[np.float64]
    status: str
    dt: float
    pieces: int
    #: each leg's target altitude [m] (None for a vehicle without one)
    targets: list[float | None]


def _centre_velocity(scenario: Scenario, leg_scn: Scenario, piece: Piece) -> tuple[float, float]:
    if scenario.track is not None:
        return scenario.track.velocity(piece.segment)
    return leg_scn.centre_velocity()


def _fly_piece(law: GuidanceLaw, vehicle: Vehicle, s0: NDArray[np.float64], piece: Piece,
               dt: float, scenario: Scenario, step: int) -> tuple[Any, int]:
    """One piece from state ``s0``; returns the result and its number of steps."""
    run = scenario.run
    length = piece.t1 - piece.t0
    h = min(dt, length)
    n_steps = max(1, int(math.ceil(length / h - 1e-9)))
    res = simulate_packed(
        type(law), type(vehicle), law.params(), law.curve.params(), vehicle.params(), s0[None],
        run.tube, length, h, record=True, record_dt=None, steady_window=run.steady_window,
        speed=float(vehicle.speed), info=SimInfo(dt=math.nan, t_final=length),
        noise_std=run.position_noise_std, noise_seed=seed_at_step(0, step))
    return res, n_steps


def fly_piecewise(scenario: Scenario) -> tuple[PiecewiseFlight, list[tuple[str, Scenario]],
                                               GuidanceLaw, Vehicle]:
    """Fly a piecewise scenario; returns the flight, the legs and the first leg's law and
    vehicle (at t = 0)."""
    legs = scenario.leg_scenarios()
    law0, veh0 = legs[0][1].build()
    estimate = scenario.estimates_wind(law0, veh0)
    dt = scenario.run.dt if scenario.run.dt is not None else veh0.default_dt()
    pos, course = scenario.start()
    state = initial_states(law0, veh0, pos[None, :], None if course is None else [course])[0]
    est = WindEstimator(scenario.wind.estimate_tau) if estimate and scenario.wind else None
    blocks: list[NDArray[np.float64]] = []
    times, leg_of, held, steps = [], [], [], []
    status, step, channels = "ok", 0, ()
    for k, piece in enumerate(plan_pieces(scenario, estimate)):
        leg_scn = legs[piece.leg][1]
        vc = _centre_velocity(scenario, leg_scn, piece)
        law, veh = leg_scn.build(centre_velocity=vc, law_wind=None if est is None else est.wind)
        res, n = _fly_piece(law, veh, state, piece, dt, scenario, step)
        m = int(np.searchsorted(res.time, res.metrics["end_time_s"].iloc[0] + 1e-12))
        rec = res.records[0, :m]
        channels = res.channels
        first = 0 if k == 0 else 1  # a piece's first sample is the previous piece's last
        blocks.append(rec[first:])
        times.append(piece.t0 + res.time[first:m])
        leg_of.append(np.full(m - first, piece.leg))
        steps.append(step + np.arange(first, m))
        held.append(np.tile(est.wind if est is not None else (math.nan, math.nan),
                            (m - first, 1)))
        if est is not None:
            _feed(est, res.time[:m] + piece.t0, rec, channels, vc, veh, scenario, step)
        step += n
        state = rec[-1, _state_columns(channels)]
        piece_status = str(res.metrics["status"].iloc[0])
        if piece_status != "ok":
            status = piece_status
            break
    t = np.concatenate(times)
    centre = scenario.centre_offset(t)
    targets = [getattr(leg[1].build()[1], "target_altitude", None) for leg in legs]
    flight = PiecewiseFlight(t=t, records=np.concatenate(blocks), channels=channels,
                             leg=np.concatenate(leg_of), step=np.concatenate(steps),
                             centre=centre,
                             wind_estimate=np.concatenate(held), status=status, dt=dt,
                             pieces=k + 1, targets=targets)
    return flight, legs, law0, veh0


def _state_columns(channels: tuple[str, ...]) -> list[int]:
    return [i for i, c in enumerate(channels) if c.startswith("state_")]


def _feed(est: WindEstimator, t: NDArray[np.float64], rec: NDArray[np.float64],
          channels: tuple[str, ...], vc: tuple[float, float], vehicle: Vehicle,
          scenario: Scenario, step: int) -> None:
    """Give the estimator each step of a piece: the chord ground velocity over the step (world
    frame: relative velocity + centre velocity, plus measurement noise), the mid-step heading
    and the air speed."""
    assert scenario.wind is not None
    ix, iy, ih = (channels.index(c) for c in ("state_x", "state_y", "state_chi"))
    h = np.diff(t)
    if h.size == 0:
        return
    vx = np.diff(rec[:, ix]) / h + vc[0]
    vy = np.diff(rec[:, iy]) / h + vc[1]
    sigma = scenario.wind.measurement_noise_std
    if sigma > 0.0:
        noise = noise_samples(np.uint64(seed_at_step(scenario.wind.seed, step)), h.size, sigma)
        vx = vx + noise[:, 0]
        vy = vy + noise[:, 1]
    psi = rec[:, ih]
    mid = psi[:-1] + 0.5 * np.angle(np.exp(1j * (psi[1:] - psi[:-1])))
    for j in range(h.size):
        est.update(t[j + 1], (vx[j], vy[j]), mid[j], float(vehicle.speed))


def _aux_stats(flight: PiecewiseFlight, mask: NDArray[np.bool_], names: tuple[str, ...],
               steady_from: float) -> dict[str, AuxStat]:
    out = {}
    ss = mask & (flight.t >= steady_from - 1e-12)
    for name in names:
        a = flight.records[mask, flight.channels.index(name)]
        s = np.abs(flight.records[ss, flight.channels.index(name)])
        out[name] = AuxStat(np.array([a.max()]), np.array([a.min()]), np.array([a.mean()]),
                            np.array([s.mean() if s.size else math.nan]))
    return out


def flight_metrics(flight: PiecewiseFlight, law: GuidanceLaw, vehicle: Vehicle,
                   scenario: Scenario, mask: NDArray[np.bool_] | None = None) -> dict[str, Any]:
    """The summary metrics of the whole flight (or of the samples in ``mask``, times from the
    first of them), with the vehicle's auxiliary metrics and the altitude range."""
    mask = np.ones(flight.t.size, dtype=bool) if mask is None else mask
    t = flight.t[mask]
    cols = ["x", "y"] + (["state_z"] if "state_z" in flight.channels else [])
    pos = flight.records[mask][:, [flight.channels.index(c) for c in cols]]
    run = scenario.run
    if t.size < 2:
        return {"status": flight.status, "end_time_s": float(t[-1] - t[0]) if t.size else 0.0}
    m = evaluate_trajectory(t - t[0], pos, law.curve, tube=run.tube,
                            steady_window=run.steady_window,
                            turn_rate_limit=vehicle.turn_rate_limit(),
                            speed=float(vehicle.speed)).as_dict()
    if m["status"] == "ok":
        m["status"] = flight.status
    names = type(vehicle).aux_names
    if names:
        stats = _aux_stats(flight, mask, names, float(t[-1]) - run.steady_window)
        for name, v in aux_metric_columns(type(vehicle), stats).items():
            m[name] = float(v[0])
    return m


def timeseries(flight: PiecewiseFlight, record_dt: float, speed: float, moving: bool
               ) -> pd.DataFrame:
    """The flight's samples decimated to ``record_dt`` [s] (every round(record_dt / dt)-th
    step, as a single run records them, and the last sample), as the columns of a single
    run's time series, plus ``leg`` (0 based), ``target_altitude`` for legs of a vehicle with
    one, ``x_world, y_world`` for a moving centre and ``wind_estimate_x/_y`` with an
    estimate."""
    t = flight.t
    every = max(1, int(round(record_dt / flight.dt)))
    idx = np.unique(np.append(np.flatnonzero(flight.step % every == 0), t.size - 1))
    df = series_frame(t[idx], flight.records[idx], flight.channels, speed)
    df["leg"] = flight.leg[idx]
    if len(flight.targets) > 1 and flight.targets[0] is not None:
        df["target_altitude"] = np.asarray(flight.targets, dtype=float)[flight.leg[idx]]
    if moving:
        df["x_world"] = df["x"].to_numpy() + flight.centre[idx, 0]
        df["y_world"] = df["y"].to_numpy() + flight.centre[idx, 1]
    if np.any(np.isfinite(flight.wind_estimate)):
        df["wind_estimate_x"] = flight.wind_estimate[idx, 0]
        df["wind_estimate_y"] = flight.wind_estimate[idx, 1]
    return df


def leg_summaries(flight: PiecewiseFlight, legs: list[tuple[str, Scenario]],
                  scenario: Scenario) -> list[dict[str, Any]]:
    """One entry per leg flown: name, start and end [s], the leg's changes and its metrics
    (times from the leg's start; its samples include the boundary sample it starts from)."""
    out = []
    start = 0.0
    for i, (name, leg_scn) in enumerate(legs):
        end = start + leg_scn.run.t_final
        mask = (flight.t >= start - 1e-9) & (flight.t <= end + 1e-9)
        if not np.any(flight.t > start + 1e-9) and i > 0:
            break  # the flight stopped before this leg
        law, veh = leg_scn.build()
        entry: dict[str, Any] = {"name": name, "start_s": start, "end_s": end}
        if scenario.legs:
            entry["changes"] = _changes(scenario, i)
        entry.update(flight_metrics(flight, law, veh, scenario, mask))
        z = (flight.records[mask, flight.channels.index("state_z")]
             if "state_z" in flight.channels else None)
        entry.update(leg_extras(flight.t[mask] - start,
                                flight.records[mask, flight.channels.index("gamma")], z,
                                getattr(veh, "target_altitude", None), scenario.run.tube))
        out.append({k: None if isinstance(v, float) and not math.isfinite(v) else v
                    for k, v in entry.items()})
        start = end
    return out


def _changes(scenario: Scenario, i: int) -> dict[str, Any]:
    """The sections leg ``i`` changes, as given."""
    if not scenario.legs:
        return {}
    spec = scenario.legs[i]
    return {s: getattr(spec, s) for s in LEG_SECTIONS if getattr(spec, s)}


def leg_extras(t: NDArray[np.float64], gamma: NDArray[np.float64],
               z: NDArray[np.float64] | None, target: float | None, tube: float
               ) -> dict[str, Any]:
    """What a leg adds to its metrics, from its samples (times ``t`` [s] from the leg's start):
    ``orbits``, the line-of-sight angle swept in turns (|Δγ| / 2π, unwrapped); with altitudes
    ``z`` and a ``target`` altitude [m], ``altitude_settle_time_s``: until the altitude stays
    within ``tube`` of the target (None if it does not end there)."""
    ok = np.isfinite(gamma)
    g = gamma[ok]
    out: dict[str, Any] = {"orbits": float(abs(np.unwrap(g)[-1] - g[0]) / (2.0 * math.pi))
                           if g.size else 0.0}
    if target is not None and z is not None and z.size:
        off = ~(np.abs(z - target) <= tube)
        if off[-1]:
            out["altitude_settle_time_s"] = None
        else:
            last = np.flatnonzero(off)
            out["altitude_settle_time_s"] = float(t[last[-1] + 1]) if last.size else 0.0
    return out


#: the metrics that are times, reported from a leg's start
_TIMES = ("tube_entry_time_s", "tube_last_exit_time_s", "tube_settle_time_s", "end_time_s")


def fly_external_legs(scenario: Scenario) -> tuple[dict[str, Any], pd.DataFrame,
                                                   GuidanceLaw, Vehicle]:
    """The legs of a flight on a vehicle flown by another simulator, each continued from the
    state the previous one ended in (``final_state``); returns the whole flight's summary with
    its ``legs``, its time series (with ``leg`` and ``target_altitude`` columns), and the first
    leg's law and vehicle."""
    from glass_guidance.sim.external import chain_records, fly_external_record

    run = scenario.run
    legs = scenario.leg_scenarios()
    pos, _ = scenario.start()
    records, entries, state, start = [], [], None, 0.0
    for i, (name, leg_scn) in enumerate(legs):
        law, veh = leg_scn.build()
        rec = fly_external_record(law, veh, pos, leg_scn.run.t_final, initial_state=state,
                                  t0=start)
        summary, ts = rec.evaluate(law.curve, tube=run.tube, steady_window=run.steady_window)
        entry: dict[str, Any] = {"name": name, "start_s": start,
                                 "end_s": start + leg_scn.run.t_final,
                                 "changes": _changes(scenario, i)}
        entry.update({k: (v - start if k in _TIMES and v is not None else v)
                      for k, v in summary.items()})
        entry.update(leg_extras(ts["t"].to_numpy() - start, ts["gamma"].to_numpy(),
                                ts["z"].to_numpy() if "z" in ts else None,
                                getattr(veh, "target_altitude", None), run.tube))
        entries.append(entry)
        records.append(rec)
        state, start = rec.final_state, start + leg_scn.run.t_final
        if rec.status != "ok":
            break
    law0, veh0 = legs[0][1].build()
    summary, ts = chain_records(records).evaluate(law0.curve, tube=run.tube,
                                                  steady_window=run.steady_window)
    ends = np.cumsum([leg.run.t_final for _, leg in legs])
    ts["leg"] = np.minimum(np.searchsorted(ends, ts["t"].to_numpy() - 1e-9), len(legs) - 1)
    targets = [getattr(leg.build()[1], "target_altitude", None) for _, leg in legs]
    if targets[0] is not None:
        ts["target_altitude"] = np.asarray(targets, dtype=float)[ts["leg"].to_numpy()]
    summary["legs"] = entries
    return summary, ts, law0, veh0
