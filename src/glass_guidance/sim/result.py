"""Result objects of batch simulations: per-run metrics and optional labelled time series."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.angles import wrap_angles
from glass_guidance.sim.layout import METRIC_NAMES, STATUSES

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SimResult", "SimInfo", "AuxStat", "RunTimeSeries", "METRIC_NAMES", "STATUS_NAMES",
           "SUMMARY_METRICS", "series_frame", "series_columns"]

#: Metric columns, in the order of the kernel's metric array; SI units.

#: the metrics a run summary (``summary.json``, a sweep row) reports, SI units
SUMMARY_METRICS = (
    "tube_entry_time_s", "tube_last_exit_time_s", "tube_settle_time_s", "initial_error_m",
    "final_error_m", "steady_state_error_m", "peak_turn_rate_rad_s", "saturated_fraction",
    "path_length_m", "turn_effort_rad2_s", "min_range_m", "max_range_m", "end_time_s",
)

#: status code -> name
STATUS_NAMES = dict(enumerate(STATUSES))


def series_columns(t: NDArray[np.float64], block: NDArray[np.float64],
                   channels: tuple[str, ...], speed: float) -> dict[str, NDArray[Any]]:
    """The columns of one run's time series from its recorded samples: ``t`` [s], the
    channels, then ``lambda = χ − γ`` (wrapped) and ``curvature = χ̇ / speed`` [1/m]."""
    block = np.asarray(block, dtype=np.float64)
    cols: dict[str, NDArray[Any]] = {"t": np.asarray(t, dtype=np.float64)}
    for j, name in enumerate(channels):
        cols[name] = block[:, j]
    cols["lambda"] = wrap_angles(cols["chi"] - cols["gamma"])
    with np.errstate(invalid="ignore", divide="ignore"):
        cols["curvature"] = cols["turn_rate"] / speed
    return cols


def _read_only(a: NDArray[Any]) -> NDArray[Any]:
    """A read-only view of ``a``: a column handed out cannot change the arrays it views."""
    view = a.view()
    view.flags.writeable = False
    return view


def series_frame(t: NDArray[np.float64], block: NDArray[np.float64], channels: tuple[str, ...],
                 speed: float) -> pd.DataFrame:
    """:func:`series_columns` as a DataFrame."""
    import pandas as pd

    return pd.DataFrame(series_columns(t, block, channels, speed))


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


class RunTimeSeries:
    """Labelled time series of one run (SI units, radians).

    Columns: ``t, x, y, chi, chi_d, chi_d_rate, turn_rate, e, d, gamma, lambda, curvature`` plus
    the vehicle's state (``state_<name>``) and auxiliary outputs.

    Parameters
    ----------
    data : pandas.DataFrame or mapping of str to array
        The columns, one row per sample. Held as given: a mapping is turned into a DataFrame
        only when :meth:`to_pandas` (or :attr:`data`) asks for one, so reading a column by
        name (``series["e"]``) does not import pandas.
    """

    def __init__(self, data: pd.DataFrame | Mapping[str, ArrayLike]) -> None:
        self._frame: pd.DataFrame | None = None
        self._columns: dict[str, NDArray[Any]] | None = None
        if isinstance(data, Mapping):
            self._columns = {str(k): _read_only(np.asarray(v)) for k, v in data.items()}
            lengths = {v.shape[0] if v.ndim else -1 for v in self._columns.values()}
            if len(lengths) > 1 or -1 in lengths:
                raise ValueError("RunTimeSeries: every column must be a 1-D array of one length")
        else:
            self._frame = data

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names, in order."""
        if self._frame is not None:
            return tuple(str(c) for c in self._frame.columns)
        assert self._columns is not None
        return tuple(self._columns)

    def __contains__(self, key: object) -> bool:
        return key in self.columns

    def __len__(self) -> int:
        if self._frame is not None:
            return len(self._frame)
        assert self._columns is not None
        return next(iter(self._columns.values())).shape[0] if self._columns else 0

    def __getitem__(self, key: str) -> NDArray[Any]:
        """Column ``key`` as an array (``KeyError`` if there is none)."""
        if self._frame is not None:  # a frame, once made, is the series (edits included)
            return self._frame[key].to_numpy()
        assert self._columns is not None
        return self._columns[key]

    @property
    def data(self) -> pd.DataFrame:
        """The series as a DataFrame (:meth:`to_pandas`)."""
        return self.to_pandas()

    @property
    def has_frame(self) -> bool:
        """Whether the series is (now) held as a DataFrame rather than as arrays."""
        return self._frame is not None

    def to_pandas(self) -> pd.DataFrame:
        """The series as a DataFrame (one row per sample); made once, then the same object."""
        if self._frame is None:
            import pandas as pd

            self._frame = pd.DataFrame(self._columns)
            self._columns = None
        return self._frame

    def __repr__(self) -> str:
        return f"RunTimeSeries({len(self)} samples, columns {list(self.columns)})"


@dataclass
class SimResult:
    """Output of :func:`glass_guidance.sim.simulate` for N runs.

    Attributes
    ----------
    metric_values : ndarray
        The numeric metrics, shape (N, len(metric_names)), SI units (NaN where undefined).
    metric_names : tuple of str
        Their names: :data:`METRIC_NAMES`, then the vehicle's declared
        :attr:`~glass_guidance.vehicles.base.Vehicle.aux_metrics`.
    status : ndarray of str
        Each run's status (:data:`STATUS_NAMES`), shape (N,).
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
    metrics : pandas.DataFrame
        (property) One row per run: the metric columns, then ``status``. Made on first use
        (reading a metric with :meth:`metric` does not need pandas).
    """

    metric_values: NDArray[np.float64]
    metric_names: tuple[str, ...]
    status: NDArray[Any]
    time: NDArray[np.float64] | None
    records: NDArray[np.float64] | None
    channels: tuple[str, ...]
    aux_stats: dict[str, AuxStat] = field(default_factory=dict)
    info: SimInfo = field(default_factory=lambda: SimInfo(dt=math.nan, t_final=math.nan))

    def __len__(self) -> int:
        return int(self.metric_values.shape[0])

    @cached_property
    def metrics(self) -> pd.DataFrame:
        """One row per run: the metric columns, then ``status``."""
        import pandas as pd

        df = pd.DataFrame(self.metric_values, columns=list(self.metric_names))
        df["status"] = self.status
        return df

    def metric(self, name: str) -> NDArray[Any]:
        """Metric ``name`` (or ``"status"``) of every run as a read-only array (NaN where
        undefined). Once :attr:`metrics` has been made, it is read from that table (edits to
        the table included)."""
        if "metrics" in self.__dict__:  # the cached table
            return _read_only(self.metrics[name].to_numpy())
        if name == "status":
            return _read_only(self.status)
        try:
            j = self.metric_names.index(name)
        except ValueError:
            raise KeyError(name) from None
        return _read_only(self.metric_values[:, j])

    def run(self, i: int = 0) -> RunTimeSeries:
        """Time series of run ``i`` (requires ``record=True``)."""
        if self.records is None or self.time is None:
            raise ValueError("time series were not recorded (simulate(..., record=True))")
        n = int(np.searchsorted(self.time, self.metric("end_time_s")[i], side="right"))
        speeds = np.atleast_1d(np.asarray(self.info.speed, dtype=float))
        speed = float(speeds[i] if speeds.size > 1 else speeds[0])
        return RunTimeSeries(series_columns(self.time[:n], self.records[i, :n], self.channels,
                                            speed))

    def to_pandas(self) -> pd.DataFrame:
        """Long table of every recorded sample with a ``run`` column."""
        import pandas as pd

        frames = []
        for i in range(len(self)):
            df = self.run(i).to_pandas()
            df.insert(0, "run", i)
            frames.append(df)
        return pd.concat(frames, ignore_index=True)
