"""The integrator's compiled pieces: array indices (from :mod:`glass_guidance.sim.layout`),
the named structures a batch is passed in, the standoff geometry of a stage and the recording
of a sample.

The run loop that uses them is :mod:`glass_guidance.sim.integrator_template`, instantiated per
vehicle by :mod:`glass_guidance.sim.integrator`; the vector path
(:mod:`glass_guidance.sim.vector`) takes the same :class:`RunOptions`, :class:`RunInputs` and
:class:`RunOutputs`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from glass_guidance.geometry.kernels import CENTRE_FRACTION, polar_state  # noqa: F401
from glass_guidance.sim.layout import BASE_CHANNELS, METRIC_NAMES, STATUSES

# indices generated from the names in glass_guidance.sim.layout
_M = {name: i for i, name in enumerate(METRIC_NAMES)}
M_FIRST = _M["tube_entry_time_s"]
M_LAST_EXIT = _M["tube_last_exit_time_s"]
M_SETTLE = _M["tube_settle_time_s"]
M_PEAK = _M["peak_turn_rate_rad_s"]
M_SATFRAC = _M["saturated_fraction"]
M_PATH = _M["path_length_m"]
M_EFFORT = _M["turn_effort_rad2_s"]
M_E0 = _M["initial_error_m"]
M_EF = _M["final_error_m"]
M_ESS = _M["steady_state_error_m"]
M_STATUS = _M["status_code"]
M_TEND = _M["end_time_s"]
M_MINR = _M["min_range_m"]
M_MAXR = _M["max_range_m"]
N_METRICS = len(METRIC_NAMES)

STATUS_OK = STATUSES.index("ok")
STATUS_INFEASIBLE = STATUSES.index("infeasible")
STATUS_CENTRE = STATUSES.index("reached-centre")
STATUS_NONFINITE = STATUSES.index("non-finite")
STATUS_LOST = STATUSES.index("lost-control")
STATUS_COARSE = STATUSES.index("step-too-coarse")
STATUS_DIVERGED = STATUSES.index("diverged")

_R = {name: i for i, name in enumerate(BASE_CHANNELS)}
R_X, R_Y, R_CHI, R_CHI_D = _R["x"], _R["y"], _R["chi"], _R["chi_d"]
R_RATE, R_OMEGA, R_E, R_D, R_GAMMA = (_R["chi_d_rate"], _R["turn_rate"], _R["e"], _R["d"],
                                      _R["gamma"])
N_BASE_CHANNELS = len(BASE_CHANNELS)


class RunOptions(NamedTuple):
    """What every run of a batch shares (Numba reads it as a named tuple).

    Attributes
    ----------
    ideal : bool
        The vehicle flies the commanded course exactly (the law sees χ = χ_d).
    rate_native : float
        1.0 for a law that commands a turn rate, else 0.0 (handed to the vehicle in ``u``).
    n_steps : int
        RK4 steps of a run (a run that does not stop early ends at ``n_steps * dt``).
    dt : float
        Step [s].
    rec_every : int
        A sample is recorded every ``rec_every`` steps.
    do_rec : bool
        Record time series into :attr:`RunOutputs.rec`.
    t_ss : float
        Length [s] of the final window of the steady-state statistics.
    naux : int
        Auxiliary outputs of the vehicle.
    law : int
        The law's index in the table of laws the integrator dispatches on (see
        :func:`glass_guidance.sim.integrator.compiled_key`); set by
        :func:`~glass_guidance.sim.integrator.prepare`. The default −1 names no law (every run
        "infeasible").
    stage_rate : bool
        Inner stages pass the command's rate (see
        :class:`~glass_guidance.sim.integrator.IntegratorKey`).
    """

    ideal: bool
    rate_native: float
    n_steps: int
    dt: float
    rec_every: int
    do_rec: bool
    t_ss: float
    naux: int
    law: int = -1
    stage_rate: bool = True


class RunInputs(NamedTuple):
    """The per-run inputs of a batch, one row (or entry) per run, C-contiguous.

    Attributes
    ----------
    lp, cp, vp : ndarray, shape (N, *)
        Packed law, curve and vehicle parameters.
    s0 : ndarray, shape (N, n_state)
        Initial states.
    eps : ndarray, shape (N,)
        Tube half-width ε [m].
    v_max : ndarray, shape (N,)
        Ground speed [m/s] above which a run stops as ``diverged``.
    noise_std : ndarray, shape (N,)
        σ [m] of the measurement noise on the position the law sees (0: off).
    noise_seed : ndarray of uint64, shape (N,)
        Seed of each run's noise.
    """

    lp: np.ndarray
    cp: np.ndarray
    vp: np.ndarray
    s0: np.ndarray
    eps: np.ndarray
    v_max: np.ndarray
    noise_std: np.ndarray
    noise_seed: np.ndarray


class RunOutputs(NamedTuple):
    """The per-run outputs of a batch, filled by the integrator (one row per run).

    Attributes
    ----------
    met : ndarray, shape (N, N_METRICS)
        Metrics (columns :data:`~glass_guidance.sim.layout.METRIC_NAMES`).
    aux_max, aux_min, aux_mean, aux_ss : ndarray, shape (N, max(naux, 1))
        Maximum, minimum, mean and steady-window mean of |·| of each auxiliary output.
    n_done : ndarray of int64, shape (N,)
        Steps integrated.
    rec : ndarray, shape (N, samples, channels), or (1, 1, channels) when not recording
        Recorded time series.
    """

    met: np.ndarray
    aux_max: np.ndarray
    aux_min: np.ndarray
    aux_mean: np.ndarray
    aux_ss: np.ndarray
    n_done: np.ndarray
    rec: np.ndarray


class Tally(NamedTuple):
    """The running metrics of one run inside the run loop (times [s], lengths [m])."""

    inside: bool
    first: float
    last_exit: float
    settle: float
    peak: float
    nsat: float
    nsamp: float
    path: float
    effort: float
    ss_sum: float
    ss_n: float
    minr: float
    maxr: float
    e0: float


@nb.njit(forceinline=True)
def _geometry(cp, x, y, u):
    # the standoff geometry of (x, y) into u[3:7]
    d, g, e, r, r1, r2 = polar_state(cp, x, y)
    u[3] = e
    u[4] = g
    u[5] = d
    u[6] = r1
    return d, g, e, r1


@nb.njit(cache=True)
def _record(rec, j, s, aux, e, d, g, w, chi_d, rate, sdot, ns, naux):
    rec[j, R_X] = s[0]
    rec[j, R_Y] = s[1]
    rec[j, R_CHI] = math.atan2(sdot[1], sdot[0])
    rec[j, R_CHI_D] = chi_d
    rec[j, R_RATE] = rate
    rec[j, R_OMEGA] = w
    rec[j, R_E] = e
    rec[j, R_D] = d
    rec[j, R_GAMMA] = g
    for m in range(ns):
        rec[j, N_BASE_CHANNELS + m] = s[m]
    for m in range(naux):
        rec[j, N_BASE_CHANNELS + ns + m] = aux[m]
