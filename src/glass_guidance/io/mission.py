"""The parts of a scenario that vary along a flight: legs, a centre track, a wind estimate.

A scenario may describe a flight in consecutive **legs** (a multi-leg mission: an approach,
then one orbit per inspection layer)::

    [[leg]]
    name = "layer 2"          # optional (default "leg N")
    duration = 40.0           # [s], > 0
    [leg.vehicle]             # fields of [vehicle] that change from this leg on
    target_altitude = 8.0
    [leg.guidance]            # fields of [guidance] (not the law itself)
    k = 0.08

Each leg starts from the state the previous one ended in; its sections are the scenario's with
the leg's fields replaced (``guidance``, ``vehicle``, and the ``wind`` velocity; the law and
the vehicle model stay those of the scenario, and the curve is the same for every leg). The
flight lasts the sum of the durations (``[run] t_final``, if given, must equal it).

``[curve] track = "file.csv"`` moves the curve's centre along a piecewise-linear track: a CSV
with a header ``t,x,y`` (time [s] from 0, strictly increasing; centre position [m], math
frame), at least two rows, read relative to the scenario file. Between rows the centre moves
at the constant velocity of that segment; after the last row it stays there. The centre at
t = 0 is the first row (``[curve] center``, if given, must equal it).

``[wind] estimate = true`` gives the law an estimate of the wind instead of the true one (see
:class:`~glass_guidance.online.wind_estimate.WindEstimator`): the estimator takes the ground
velocity of every integration step (the chord velocity over the step, with white noise of
``measurement_noise_std`` [m/s] per component), the heading and the air speed, with time
constant ``estimate_tau`` [s]; the law reads the estimate every ``estimate_dt`` [s] and holds
it in between (it starts from no wind).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from glass_guidance.core.limits import MAX_LENGTH
from glass_guidance.io.spec_base import NonNeg, Point2, Pos, ScenarioError, Spec

__all__ = ["LegSpec", "WindSpec", "CentreTrack", "load_track", "LEG_SECTIONS"]

#: the sections a leg may change
LEG_SECTIONS = ("guidance", "vehicle", "wind")


class LegSpec(Spec):
    """``[[leg]]``: one leg of a multi-leg flight (module docstring)."""

    name: str | None = None
    duration: Pos
    guidance: dict[str, Any] = {}
    vehicle: dict[str, Any] = {}
    wind: dict[str, Any] = {}


class WindSpec(Spec):
    """``[wind]``: a steady wind ``velocity = [w_x, w_y]`` [m/s] (math frame), known to the law
    or (``estimate = true``) estimated in flight (module docstring)."""

    velocity: Point2 = [0.0, 0.0]
    estimate: bool = False
    estimate_tau: Pos = 5.0
    estimate_dt: Pos = 0.2
    measurement_noise_std: NonNeg = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)


@dataclass(frozen=True)
class CentreTrack:
    """A piecewise-linear track of the curve's centre: times ``t`` [s] (from 0, increasing) and
    positions ``xy`` [m] (shape (N, 2), math frame); held at the last row after it ends."""

    t: NDArray[np.float64]
    xy: NDArray[np.float64]
    source: str

    def velocity(self, k: int) -> tuple[float, float]:
        """Centre velocity [m/s] on segment ``k`` (from row k to k + 1); (0, 0) past the end."""
        if k >= self.t.size - 1:
            return (0.0, 0.0)
        dt = self.t[k + 1] - self.t[k]
        return (float((self.xy[k + 1, 0] - self.xy[k, 0]) / dt),
                float((self.xy[k + 1, 1] - self.xy[k, 1]) / dt))

    def segment(self, t: float) -> int:
        """Index of the segment that holds time ``t`` [s] (N − 1 past the last row)."""
        return int(np.searchsorted(self.t, t, side="right")) - 1

    def offset(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Centre displacement since t = 0 [m] at times ``t``: shape (len(t), 2)."""
        return np.column_stack([np.interp(t, self.t, self.xy[:, i]) - self.xy[0, i]
                                for i in (0, 1)])


def load_track(path: str | Path, field: str = "curve.track") -> CentreTrack:
    """Read a centre track CSV (module docstring).

    Raises
    ------
    ScenarioError
        A missing or malformed file, one line naming ``field`` and what is wrong.
    """
    path = Path(path)
    where = f"{field}: {path}"
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise ScenarioError(f"{where}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{where}: cannot read file ({exc})") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows or [c.strip() for c in rows[0]] != ["t", "x", "y"]:
        raise ScenarioError(f"{where}: the first line must be the header t,x,y")
    if len(rows) < 3:
        raise ScenarioError(f"{where}: a track needs at least two rows, got {len(rows) - 1}")
    try:
        data = np.array([[float(c) for c in r] for r in rows[1:]])
    except ValueError:
        raise ScenarioError(f"{where}: every row must be three numbers t,x,y") from None
    if data.ndim != 2 or data.shape[1] != 3:
        raise ScenarioError(f"{where}: every row must be three numbers t,x,y")
    if not np.all(np.isfinite(data)):
        raise ScenarioError(f"{where}: the track has a non-finite number")
    t, xy = data[:, 0], data[:, 1:]
    if t[0] != 0.0:
        raise ScenarioError(f"{where}: the track must start at t = 0, got t = {t[0]:g}")
    if np.any(np.diff(t) <= 0.0):
        k = int(np.flatnonzero(np.diff(t) <= 0.0)[0]) + 2
        raise ScenarioError(f"{where}: times must be strictly increasing (row {k})")
    if np.any(np.abs(xy) > MAX_LENGTH):
        raise ScenarioError(f"{where}: positions must be within ±{MAX_LENGTH:g} m")
    speed = np.hypot(*np.diff(xy, axis=0).T) / np.diff(t)
    if not np.all(np.isfinite(speed)):
        raise ScenarioError(f"{where}: a segment's velocity overflows")
    return CentreTrack(t=t, xy=xy, source=str(path))


def check_track_centre(track: CentreTrack, center: list[float] | None, source: str) -> None:
    """``[curve] center``, if given, must be the track's first point."""
    if center is not None and not (math.isclose(center[0], track.xy[0, 0], abs_tol=1e-9)
                                   and math.isclose(center[1], track.xy[0, 1], abs_tol=1e-9)):
        raise ScenarioError(f"{source}: curve.center: {center} differs from the track's first "
                            f"point {track.xy[0].tolist()} (give one or make them equal)")
