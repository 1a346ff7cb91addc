"""Figure of an inspection plan: plan view (footprint, standoff band, planned curve beside the
best circle, start) and side view (the structure and the layers)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath

__all__ = ["plan_figure"]


def _ring_path(geom: Any) -> MplPath:
    """Matplotlib path of a shapely polygon (exterior and holes)."""
    verts, codes = [], []
    for ring in [geom.exterior, *geom.interiors]:
        c = np.asarray(ring.coords)
        verts.append(c)
        codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(c) - 2) + [MplPath.CLOSEPOLY]
    return MplPath(np.concatenate(verts), codes)


def plan_figure(plan: Any) -> Figure:
    """Two panels for a :class:`~glass_guidance.planning.plan.Plan` (x East, y North, metres)."""
    fp = plan.footprint
    d = plan.standoff
    m, cm = plan.metrics, plan.circle_metrics
    fig = Figure(figsize=(12.0, 5.6), layout="tight")
    ax, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.25, 1.0]})

    band = fp.polygon.buffer(d + max(m["max_excess_m"], 0.0), quad_segs=32).difference(
        fp.polygon.buffer(d, quad_segs=32))
    geoms = getattr(band, "geoms", [band])
    for i, g in enumerate(geoms):
        if g.is_empty:
            continue
        ax.add_patch(PathPatch(_ring_path(g), facecolor="tab:green", alpha=0.18, lw=0,
                               label=(f"standoff band D..D+{m['max_excess_m']:.2f} m"
                                      if i == 0 else None)))
    off = np.asarray(fp.polygon.buffer(d, quad_segs=32).exterior.coords)
    ax.plot(off[:, 0], off[:, 1], color="tab:green", lw=0.8, ls=":", label=f"D = {d:g} m")
    ax.add_patch(PathPatch(_ring_path(fp.polygon), facecolor="0.6", edgecolor="k", lw=1.0,
                           label="footprint"))
    if not fp.convex:
        h = np.vstack([fp.hull, fp.hull[:1]])
        ax.plot(h[:, 0], h[:, 1], color="0.3", lw=0.8, ls="--", label="convex hull")
    p = plan.curve.points(2001)
    ax.plot(p[:, 0], p[:, 1], color="tab:blue", lw=2.0,
            label=(f"{plan.curve.name}: excess {m['max_excess_m']:.2f} m, "
                   f"L {m['path_length_m']:.1f} m"))
    q = plan.fit.circle.points(721)
    ax.plot(q[:, 0], q[:, 1], color="tab:red", lw=1.2, ls="--",
            label=(f"best circle: excess {cm['max_excess_m']:.2f} m, "
                   f"L {cm['path_length_m']:.1f} m"))
    sx, sy = plan.start
    ax.plot([sx], [sy], "k^", ms=7, label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x (East) [m]")
    ax.set_ylabel("y (North) [m]")
    ax.set_title(f"Plan view: R_curv,min {m['min_radius_of_curvature_m']:.1f} m "
                 f"(limit {plan.speed / plan.omega_max:.1f} m)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    pad = d
    allx = np.concatenate([q[:, 0], [sx]])
    ally = np.concatenate([q[:, 1], [sy]])
    ax.set_xlim(allx.min() - pad, allx.max() + pad)
    ax.set_ylim(ally.min() - pad, ally.max() + pad * 2.5)

    # side view along the curve's major axis
    u = np.array([math.cos(plan.curve.rotation), math.sin(plan.curve.rotation)])
    proj = fp.hull @ u
    cproj = p @ u
    lo, hi = float(proj.min()), float(proj.max())
    alts = [ly["altitude_m"] for ly in plan.layers]
    height = fp.height_m if fp.height_m is not None else plan.layer_source.get(
        "structure_height_m")
    top = height if height else max(alts) * 1.1
    side.fill_between([lo, hi], 0.0, top, color="0.6", edgecolor="k", zorder=2,
                      label="structure" + ("" if height else " (height unknown)"))
    span = (float(cproj.min()), float(cproj.max()))
    hi_img = plan.layer_source.get("image_height_m")
    if hi_img:
        for i, z in enumerate(alts):
            side.fill_between(span, z - hi_img / 2, z + hi_img / 2, color="tab:orange",
                              alpha=0.15, lw=0, zorder=1,
                              label="image coverage at D" if i == 0 else None)
    for i, z in enumerate(alts):
        side.plot(span, [z, z], color="tab:blue", lw=1.5, marker="|", zorder=3,
                  label="layers (curve extent)" if i == 0 else None)
        side.text(span[1], z, f" {z:.1f} m", va="center", fontsize=7)
    side.set_xlabel("along the curve's major axis [m]")
    side.set_ylabel("altitude above ground [m]")
    src = plan.layer_source.get("method", "")
    side.set_title(f"Side view: {len(alts)} layer(s), {src}, k = {plan.gain['k']:.4g} 1/m")
    side.set_ylim(0.0, max(top, max(alts)) * 1.15 + 1.0)
    side.set_xlim(span[0] - d, span[1] + 2.5 * d)
    side.grid(True, lw=0.3)
    side.legend(loc="upper left", fontsize=7)
    return fig
