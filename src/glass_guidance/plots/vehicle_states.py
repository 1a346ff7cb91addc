"""The 6-DOF companion figure of ``glass run``: altitude, attitude, yaw and rotor speeds.

The planar panels (:func:`glass_guidance.plots.figures.scenario_figure`) show guidance; a
multirotor also has an altitude loop, an attitude cascade and rotors with a speed range. This
figure draws them from a run's time series, whatever vehicle flew it:

* compiled vehicles declare their channels (``state_names`` → columns ``state_<name>``,
  ``aux_names`` → columns ``<name>``); they are read from the vehicle registry at run time, so a
  renamed channel is followed, not hard-coded;
* a vehicle flown by another simulator (no declared channels) is read from its columns.

A panel is drawn only when its channels exist; a planar run gets no figure at all.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from glass_guidance.plots.series import common_unwrap_deg, unwrapped_deg

if TYPE_CHECKING:
    from typing import TypeAlias

    import pandas as pd

    from glass_guidance.sim.result import RunTimeSeries

    #: a run's samples by column: a DataFrame or a RunTimeSeries
    Samples: TypeAlias = pd.DataFrame | RunTimeSeries

__all__ = ["vehicle_state_figure", "has_vehicle_states", "vehicle_channels", "rotor_limits",
           "PANELS"]

#: Panel titles, in drawing order (each drawn only when its channels exist).
PANELS = ("Altitude", "Roll", "Pitch", "Yaw", "Rotor speeds", "Tilt")

#: Accepted names of each quantity (first match wins).
_ALIASES = {
    "z": ("z", "pos_z", "altitude"),
    "phi": ("phi", "roll"),
    "theta": ("theta", "pitch"),
    "psi": ("psi", "yaw"),
    "tilt": ("tilt",),
}
_CMD_SUFFIXES = ("_cmd", "_d")
_ROTOR = re.compile(r"^(?:omega|rotor)(?:_speed)?_?(\d+)$")


def vehicle_channels(timeseries: Samples, model: str | None) -> dict[str, str]:
    """Map each declared channel name of ``model`` to its column in ``timeseries``.

    Parameters
    ----------
    timeseries : DataFrame or RunTimeSeries
        A run's time series (``glass run``'s ``timeseries.csv``).
    model : str or None
        Registered vehicle name; its ``state_names`` / ``aux_names`` are looked up in the
        vehicle registry. A vehicle that declares none (flown by another simulator) maps its
        own columns.

    Returns
    -------
    dict
        Channel name -> column name, only for columns present.
    """
    from glass_guidance.vehicles import VEHICLES

    cols = set(timeseries.columns)
    cls = VEHICLES[model] if model is not None and model in VEHICLES else None
    states = tuple(getattr(cls, "state_names", ()))
    aux = tuple(getattr(cls, "aux_names", ()))
    out: dict[str, str] = {}
    if states or aux:
        for n in states:
            if f"state_{n}" in cols:
                out[n] = f"state_{n}"
        for n in aux:
            if n in cols:
                out.setdefault(n, n)
    else:
        out = {c: c for c in timeseries.columns}
    return out


def _find(ch: Mapping[str, str], key: str) -> str | None:
    for name in _ALIASES.get(key, (key,)):
        if name in ch:
            return name
    return None


def _command(ch: Mapping[str, str], name: str | None) -> str | None:
    if name is None:
        return None
    for suffix in _CMD_SUFFIXES:
        if name + suffix in ch:
            return name + suffix
    return None


def rotor_limits(vehicle: Mapping[str, Any]) -> tuple[float | None, float | None]:
    """Rotor speed range (Ω_min, Ω_max) [rad/s] from a vehicle's ``describe()`` (None: not
    declared)."""
    def get(*keys: str) -> float | None:
        for k in keys:
            v = vehicle.get(k)
            if isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v):
                return float(v)
        return None

    return (get("omega_min", "rotor_speed_min"), get("omega_max", "rotor_speed_max"))


def _legend(ax: Axes) -> None:
    # right of the axes, outside it: never over a curve
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False,
              borderaxespad=0.0)


def _col(ts: Samples, ch: Mapping[str, str], name: str) -> np.ndarray:
    return np.asarray(ts[ch[name]], dtype=float)


def _altitude(ax: Axes, t: np.ndarray, ts: Samples, ch: Mapping[str, str], z: str,
              vehicle: Mapping[str, Any]) -> None:
    ax.plot(t, _col(ts, ch, z), lw=1.3, color="C0", label="altitude z")
    z_d = vehicle.get("target_altitude")
    if "target_altitude" in ts:  # a multi-leg flight: the target of each leg
        ax.step(t, np.asarray(ts["target_altitude"], dtype=float), where="post", color="C3",
                ls="--", lw=1.1, label="target z_d (per leg)")
    elif isinstance(z_d, int | float):
        ax.axhline(float(z_d), color="C3", ls="--", lw=1.1, label=f"target z_d = {z_d:g} m")
    ax.set(ylabel="z [m] (up)", title=PANELS[0])


def _angle(ax: Axes, t: np.ndarray, ts: Samples, ch: Mapping[str, str], name: str,
           sym: str, title: str, limit: Any = None) -> None:
    """An attitude angle [deg] with its command (dashed) and its limit (dotted), if recorded."""
    ax.plot(t, np.degrees(_col(ts, ch, name)), lw=1.3, color="C0", label=sym)
    cmd = _command(ch, name)
    if cmd is not None:
        ax.plot(t, np.degrees(_col(ts, ch, cmd)), "--", lw=1.0, color="C3",
                label=f"{sym} command")
    if isinstance(limit, int | float) and not isinstance(limit, bool):
        ax.axhline(limit, color="0.4", ls=":", lw=1.0, label=f"±{limit:g}° limit")
        ax.axhline(-limit, color="0.4", ls=":", lw=1.0)
    ax.set(ylabel=f"{sym} [deg]", title=title)


def _yaw(ax: Axes, t: np.ndarray, ts: Samples, ch: Mapping[str, str]) -> None:
    psi = _find(ch, "psi")
    assert psi is not None
    cmd = _command(ch, psi)
    if cmd is None:
        ax.plot(t, unwrapped_deg(_col(ts, ch, psi)), lw=1.3, color="C0", label="yaw ψ")
    else:
        a, c = common_unwrap_deg(_col(ts, ch, psi), _col(ts, ch, cmd))
        ax.plot(t, a, lw=1.6, color="C0", label="yaw ψ")
        ax.plot(t, c, "--", lw=1.1, color="C3", label="command (same unwrap)")
    ax.set(ylabel="ψ [deg] (unwrapped)", title=PANELS[3])


def _rotors(ax: Axes, t: np.ndarray, ts: Samples, ch: Mapping[str, str],
            rotors: list[tuple[int, str]], vehicle: Mapping[str, Any]) -> None:
    for k, name in rotors:
        ax.plot(t, _col(ts, ch, name), lw=1.0, label=f"Ω{k}")
    lo_cmd = next((n for n in ("omega_cmd_min",) if n in ch), None)
    hi_cmd = next((n for n in ("omega_cmd_max",) if n in ch), None)
    if lo_cmd and hi_cmd:
        ax.plot(t, _col(ts, ch, lo_cmd), color="0.55", lw=0.8, ls=(0, (1, 1)),
                label="commanded min / max")
        ax.plot(t, _col(ts, ch, hi_cmd), color="0.55", lw=0.8, ls=(0, (1, 1)))
    w_min, w_max = rotor_limits(vehicle)
    if w_max is not None:
        ax.axhline(w_max, color="k", ls="--", lw=1.1, label=f"Ω_max = {w_max:g} rad/s")
    if w_min is not None:
        ax.axhline(w_min, color="k", ls="-.", lw=1.1, label=f"Ω_min = {w_min:g} rad/s")
    ax.set(ylabel="rotor speed [rad/s]", title=PANELS[4])


def has_vehicle_states(timeseries: Samples, vehicle: Mapping[str, Any]) -> bool:
    """True when :func:`vehicle_state_figure` has something to draw for this run (an altitude
    or rotor-speed channel): the caller writes ``figure_6dof.png`` only then."""
    ch = vehicle_channels(timeseries, vehicle.get("model"))
    return _find(ch, "z") is not None or any(_ROTOR.match(n) for n in ch)


def vehicle_state_figure(timeseries: Samples, vehicle: Mapping[str, Any], *,
                         title: str | None = None) -> Figure | None:
    """Altitude, roll, pitch, yaw (each with its command), rotor speeds (with their range) and
    tilt of one run; ``None`` when the run has neither altitude nor rotors (a planar vehicle).

    Parameters
    ----------
    timeseries : DataFrame or RunTimeSeries
        The run's time series (column ``t`` [s], angles [rad], rotor speeds [rad/s]).
    vehicle : mapping
        The vehicle's ``describe()``: ``model`` selects the declared channels;
        ``target_altitude`` [m], ``omega_min`` / ``omega_max`` [rad/s], ``phi_max_deg`` and
        ``theta_max_deg`` [deg] draw the target and limit lines when present (a
        ``target_altitude`` column of ``ts``, as a multi-leg flight has, takes precedence).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure or None
        One axes per available panel of :data:`PANELS`, in that order, sharing the time axis;
        each legend sits right of its axes.
    """
    ch = vehicle_channels(timeseries, vehicle.get("model"))
    if "t" not in timeseries:
        raise ValueError("vehicle_state_figure: the time series has no column 't'")
    t = np.asarray(timeseries["t"], dtype=float)
    panels: list[partial[None]] = []
    z = _find(ch, "z")
    if z is not None:
        panels.append(partial(_altitude, t=t, ts=timeseries, ch=ch, z=z, vehicle=vehicle))
    for key, sym, panel, lim in (("phi", "φ", PANELS[1], "phi_max_deg"),
                                 ("theta", "θ", PANELS[2], "theta_max_deg")):
        name = _find(ch, key)
        if name is not None:
            panels.append(partial(_angle, t=t, ts=timeseries, ch=ch, name=name, sym=sym,
                                  title=panel, limit=vehicle.get(lim)))
    if _find(ch, "psi") is not None:
        panels.append(partial(_yaw, t=t, ts=timeseries, ch=ch))
    rotors = sorted((int(m.group(1)), n) for n in ch if (m := _ROTOR.match(n)))
    if rotors:
        panels.append(partial(_rotors, t=t, ts=timeseries, ch=ch, rotors=rotors,
                              vehicle=vehicle))
    tilt = _find(ch, "tilt")
    if tilt is not None:  # no limit line: the limits are per axis (roll, pitch)
        panels.append(partial(_angle, t=t, ts=timeseries, ch=ch, name=tilt, sym="tilt",
                              title=PANELS[5]))
    if z is None and not rotors:
        return None
    rows = (len(panels) + 1) // 2
    fig = Figure(figsize=(13.0, 2.8 * rows + 0.6), layout="constrained")
    grid = fig.add_gridspec(rows, 2)
    axes: list[Axes] = []
    for i, draw in enumerate(panels):
        ax = fig.add_subplot(grid[i // 2, i % 2], sharex=axes[0] if axes else None)
        draw(ax=ax)
        axes.append(ax)
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        _legend(ax)
    if title:
        fig.suptitle(title)
    return fig
