"""Result objects of batch simulations: per-run metrics and optional labelled time series."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.angles import wrap_angles
from glass_guidance.sim.layout import METRIC_NAMES, STATUSES

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SimResult", "SimInfo", "AuxStat", "RunTimeSeries", "METRIC_NAMES", "STATUS_NAMES",
           "SUMMARY_METRICS", "series_frame"]

#: Metric columns, in the order of the kernel's metric array; SI units.

#: the metrics a run summary (``summary.json``, a sweep row) reports, SI units
SUMMARY_METRICS = (
    "tube_entry_time_s", "tube_last_exit_time_s", "tube_settle_time_s", "initial_error_m",
    "final_error_m", "steady_state_error_m", "peak_turn_rate_rad_s", "saturated_fraction",
    "path_length_m", "turn_effort_rad2_s", "min_range_m", "max_range_m", "end_time_s",
)

#: status code -> name
STATUS_NAMES = dict(enumerate(STATUSES))


def series_frame(t: NDArray[np.float64], block: NDArray[np.float64], channels: tuple[str, ...],
                 speed: float) -> pd.DataFrame:
    """The time series of one run from its recorded samples: ``t`` [s], the channels, then
    ``lambda = χ − γ`` (wrapped) and ``curvature = χ̇ / speed`` [1/m]."""
    import pandas as pd

    df = pd.DataFrame(block, columns=list(channels))
    df.insert(0, "t", t)
    df["lambda"] = wrap_angles(df["chi"].to_numpy() - df["gamma"].to_numpy())
    with np.errstate(invalid="ignore", divide="ignore"):
        df["curvature"] = df["turn_rate"].to_numpy() / speed
    return df


class AuxStat(NamedTuple):
    """Per-run statistics of one auxiliary vehicle output (arrays of one value per run)."""

    max: NDArray[np.float64]
    min: NDArray[np.float64]
    mean: NDArray[np.float64]
    #: mean of |value| over the steady window (the last ``steady_window`` seconds)
    steady_abs_mean: NDArray[np.float64]


@dataclass
class SimInfo:
    """What a batch simulation was run with.

    Attributes
    ----------
    dt : float
        RK4 step [s] actually used (``t_final`` divided into whole steps).
    t_final : float
        Simulated time [s].
    speed : ndarray
        Nominal ground speed V [m/s] of each run (for the curvature channel; NaN if unknown).
    steady_window : float
        Length [s] of the final window of ``steady_state_error_m``.
    tube : float
        Tube half-width ε [m] (NaN when runs differ).
    law, vehicle : dict
        ``describe()`` of the law and the vehicle (empty when runs differ).
    extra : dict
        Annotations of the study that made the result (e.g. ``glass compare``'s gain mode).
    """

    dt: float
    t_final: float
    speed: NDArray[np.float64] = field(default_factory=lambda: np.array([math.nan]))
    steady_window: float = 20.0
    tube: float = math.nan
    law: dict[str, Any] = field(default_factory=dict)
    vehicle: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class RunTimeSeries:
    """Labelled time series of one run (SI units, radians).

    Columns: ``t, x, y, chi, chi_d, chi_d_rate, turn_rate, e, d, gamma, lambda, curvature`` plus
    the vehicle's state (``state_<name>``) and auxiliary outputs.
    """

    data: pd.DataFrame

    def __getitem__(self, key: str) -> NDArray[np.float64]:
        return self.data[key].to_numpy()

    def to_pandas(self) -> pd.DataFrame:
        """The series as a DataFrame (one row per sample)."""
        return self.data


@dataclass
class SimResult:
    """Output of :func:`glass_guidance.sim.simulate` for N runs.

    Attributes
    ----------
    metrics : pandas.DataFrame
        One row per run, columns :data:`METRIC_NAMES`, the vehicle's declared
        :attr:`~glass_guidance.vehicles.base.Vehicle.aux_metrics`, and ``status``.
    time : ndarray or None
        Sample times [s] of the recorded series, shape (n_samples,).
    records : ndarray or None
        Recorded channels, shape (N, n_samples, n_channels), or None when not recorded.
    channels : tuple of str
        Names of the recorded channels.
    aux_stats : dict
        Per-run statistics of each auxiliary vehicle output, ``{name: AuxStat}``.
    info : SimInfo
        Law, vehicle, step and tube used.
    """

    metrics: pd.DataFrame
    time: NDArray[np.float64] | None
    records: NDArray[np.float64] | None
    channels: tuple[str, ...]
    aux_stats: dict[str, AuxStat] = field(default_factory=dict)
    info: SimInfo = field(default_factory=lambda: SimInfo(dt=math.nan, t_final=math.nan))

    def __len__(self) -> int:
        return len(self.metrics)

    def metric(self, name: str) -> NDArray[np.float64]:
        """Column ``name`` of the metrics table as an array (NaN where undefined)."""
        return self.metrics[name].to_numpy()

    def run(self, i: int = 0) -> RunTimeSeries:
        """Time series of run ``i`` (requires ``record=True``)."""
        if self.records is None or self.time is None:
            raise ValueError("time series were not recorded (simulate(..., record=True))")
        n = int(np.searchsorted(self.time, self.metrics["end_time_s"].iloc[i], side="right"))
        speeds = np.atleast_1d(np.asarray(self.info.speed, dtype=float))
        speed = float(speeds[i] if speeds.size > 1 else speeds[0])
        return RunTimeSeries(series_frame(self.time[:n], self.records[i, :n], self.channels,
                                          speed))

    def to_pandas(self) -> pd.DataFrame:
        """Long table of every recorded sample with a ``run`` column."""
        frames = []
        for i in range(len(self)):
            df = self.run(i).to_pandas()
            df.insert(0, "run", i)
            frames.append(df)
        import pandas as pd

        return pd.concat(frames, ignore_index=True)
