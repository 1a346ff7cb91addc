"""Fit a standoff curve (circle, ellipse, Lamé) around a footprint polygon.

Problem
    Given a footprint polygon P (simple; convex or not), a standoff distance D [m] and a
    smallest admissible
    radius of curvature R_min = V/ω_max [m], find a curve C (centre, semi-axes a, b, exponent
    n >= 2 and rotation all free) that minimises the largest excess of the distance over D,

        max_{p in C} dist(p, P) − D,

    subject to ``dist(p, P) >= D`` and ``radius of curvature >= R_min`` at every sample p.

Method
    The problem is solved in the frame of the footprint's minimum-area rectangle (its long side
    along x, its centre at the origin), so the answer for a rotated or shifted footprint is the
    same curve rotated or shifted. The max is written in epigraph form (minimise t with
    ``dist − D <= t``) and solved by SLSQP on ``n_samples`` polar samples, from several starting
    exponents (the rectangle grown by D) and from the fitted ellipse; a tiny weight on the
    path length breaks ties. The
    result is then checked on 10^4 samples; a violation of the distance constraint beyond
    1 mm (possible between samples) is removed by growing the curve's semi-axes.

    The best circle has a closed form: the minimum enclosing circle of P grown by D (and to at
    least R_min).

    A non-convex footprint is fitted through the distance to the footprint itself (the curves
    are convex, so they enclose its convex hull; the minimum rectangle is the hull's).
    Distances are signed (negative inside P), so an infeasible iterate is pushed out.

Conventions: math frame (x East, y North), angles CCW from +x in radians, lengths in metres.
For n > 2 the Lamé curve's curvature vanishes at the ends of its axes and peaks near its
"corners": the radius constraint matters there, and it is evaluated on the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from glass_guidance.geometry import kernels as _k
from glass_guidance.geometry.curves import Circle, Curve, Ellipse, Lame

__all__ = ["CurveMetrics", "FitResult", "fit_standoff_curve", "best_circle", "curve_metrics",
           "polar_samples", "signed_distance", "N_CHECK"]

#: samples used to check and report a curve
N_CHECK = 10_000
#: largest exponent searched (the curve is then within ~1/n of a rectangle)
N_MAX = 40.0


@nb.njit(cache=True)
def _polar_many(cp, gammas):  # pragma: no cover - compiled
    out = np.empty((3, gammas.size))
    for i in range(gammas.size):
        r, r1, r2 = _k.curve_polar(cp, gammas[i])
        out[0, i] = r
        out[1, i] = r1
        out[2, i] = r2
    return out


def polar_samples(curve_params: NDArray[np.float64], n: int) -> dict[str, NDArray[np.float64]]:
    """Sample a packed curve at ``n`` polar angles γ uniformly spaced on [−π, π).

    Returns
    -------
    dict
        ``gamma`` [rad], ``x``, ``y`` [m], ``r`` [m], ``dr`` [m/rad], ``kappa`` (curvature
        [1/m], positive convex) and ``ds`` (arc length per unit γ, [m/rad]).
    """
    cp = np.asarray(curve_params, dtype=float)
    g = np.linspace(-math.pi, math.pi, n, endpoint=False)
    r, r1, r2 = _polar_many(cp, g)
    q = r * r + r1 * r1
    kappa = (r * r + 2 * r1 * r1 - r * r2) / q ** 1.5
    return {"gamma": g, "x": cp[1] + r * np.cos(g), "y": cp[2] + r * np.sin(g), "r": r,
            "dr": r1, "kappa": kappa, "ds": np.sqrt(q)}


def signed_distance(x: NDArray[np.float64], y: NDArray[np.float64],
                    vertices: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed distance [m] of points to a simple polygon (positive outside, negative inside).

    ``vertices`` (k, 2), not closed, either orientation; convex or not (inside by the
    even-odd rule).
    """
    v0 = vertices
    v1 = np.roll(vertices, -1, axis=0)
    e = v1 - v0  # (k, 2)
    px = x[:, None] - v0[None, :, 0]
    py = y[:, None] - v0[None, :, 1]
    ll = np.einsum("ij,ij->i", e, e)
    t = np.clip((px * e[None, :, 0] + py * e[None, :, 1]) / ll[None, :], 0.0, 1.0)
    dx = px - t * e[None, :, 0]
    dy = py - t * e[None, :, 1]
    dist = np.sqrt(np.min(dx * dx + dy * dy, axis=1))
    # even-odd ray casting along +x
    y0, y1 = v0[None, :, 1], v1[None, :, 1]
    straddle = (y0 > y[:, None]) != (y1 > y[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = v0[None, :, 0] + (y[:, None] - y0) * e[None, :, 0] / (y1 - y0)
    inside = np.sum(straddle & (x[:, None] < xc), axis=1) % 2 == 1
    return np.where(inside, -dist, dist)


@dataclass(frozen=True)
class CurveMetrics:
    """Standoff metrics of a curve around a footprint (all on :data:`N_CHECK` samples).

    Attributes
    ----------
    min_distance_m, max_distance_m : float
        Smallest / largest distance from the curve to the footprint [m].
    max_excess_m : float
        ``max_distance_m − D`` [m].
    path_length_m : float
        Length of the closed curve [m].
    min_radius_of_curvature_m : float
        Smallest radius of curvature [m] (``inf`` nowhere; a Lamé curve's is infinite at its
        axes' ends, finite near its corners).
    """

    min_distance_m: float
    max_distance_m: float
    max_excess_m: float
    path_length_m: float
    min_radius_of_curvature_m: float

    def as_dict(self) -> dict[str, float]:
        """Metrics as a plain dict (JSON-ready)."""
        return {k: float(v) for k, v in self.__dict__.items()}


def curve_metrics(curve: Curve, vertices: NDArray[np.float64], standoff: float,
                  n: int = N_CHECK) -> CurveMetrics:
    """Metrics of ``curve`` around the polygon ``vertices`` ((k, 2), not closed) [m]."""
    s = polar_samples(curve.params(), n)
    d = signed_distance(s["x"], s["y"], vertices)
    kmax = float(np.max(s["kappa"]))
    return CurveMetrics(
        min_distance_m=float(d.min()), max_distance_m=float(d.max()),
        max_excess_m=float(d.max() - standoff),
        path_length_m=float(np.sum(s["ds"]) * 2 * math.pi / n),
        min_radius_of_curvature_m=math.inf if kmax <= 0 else 1.0 / kmax)


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_standoff_curve`.

    Attributes
    ----------
    curve : Curve
        The chosen curve (world frame): the candidate with the smallest largest excess.
    metrics : CurveMetrics
        Its metrics against the footprint polygon.
    circle : Circle
        The best circle.
    circle_metrics : CurveMetrics
        Its metrics.
    candidates : dict
        Every candidate fitted, by type: ``{"circle": (curve, metrics), "ellipse": ...,
        "lame": ...}``.
    status : str
        ``"ok"``, or why the chosen curve cannot be trusted.
    """

    curve: Curve
    metrics: CurveMetrics
    circle: Circle
    circle_metrics: CurveMetrics
    candidates: dict[str, tuple[Curve, CurveMetrics]] = field(repr=False)
    status: str = "ok"


def _ccw(vertices: NDArray[np.float64]) -> NDArray[np.float64]:
    v = np.asarray(vertices, dtype=float)
    if len(v) > 3 and np.array_equal(v[0], v[-1]):  # a closing vertex
        v = v[:-1]
    area2 = np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    return v if area2 > 0 else v[::-1]


def _rectangle_frame(vertices: NDArray[np.float64]) -> tuple[NDArray[np.float64], float,
                                                             float, float]:
    """Centre, angle and half sides (long, short) of the minimum-area enclosing rectangle."""
    from shapely.geometry import Polygon

    rect = Polygon(vertices).minimum_rotated_rectangle
    c = np.asarray(rect.exterior.coords)[:4]
    e1 = c[1] - c[0]
    e2 = c[2] - c[1]
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    long_edge = e1 if l1 >= l2 else e2
    ang = math.atan2(long_edge[1], long_edge[0])
    ang = (ang + math.pi / 2) % math.pi - math.pi / 2  # in [−π/2, π/2)
    return c.mean(axis=0), ang, max(l1, l2) / 2, min(l1, l2) / 2


def best_circle(vertices: NDArray[np.float64], standoff: float, min_radius: float) -> Circle:
    """Smallest circle at least ``standoff`` from the polygon everywhere.

    A circle around a polygon keeps it at distance >= D exactly when the polygon lies in the
    concentric disc of radius r − D (the farthest vertex is then at D from the circle), so the
    answer is the minimum enclosing circle grown by D (and to at least ``min_radius``).
    """
    import shapely
    from shapely.geometry import Polygon

    poly = Polygon(vertices)
    mbc = shapely.minimum_bounding_circle(poly)
    cx, cy = mbc.centroid.x, mbc.centroid.y
    rad = float(np.max(np.hypot(vertices[:, 0] - cx, vertices[:, 1] - cy)))
    return Circle(center=(float(cx), float(cy)), radius=max(rad + standoff, min_radius))


def _make(kind: str, p: NDArray[np.float64], centre, ang: float, scale: float) -> Curve:
    """Curve from optimiser variables p = [cx, cy, rot, a, b, n] in the rectangle frame."""
    ca, sa = math.cos(ang), math.sin(ang)
    cx = centre[0] + scale * (ca * p[0] - sa * p[1])
    cy = centre[1] + scale * (sa * p[0] + ca * p[1])
    rot = ang + p[2]
    a, b = scale * p[3], scale * p[4]
    if a < b:  # canonical: a >= b, rotation in [−π/2, π/2)
        a, b, rot = b, a, rot + math.pi / 2
    rot = float((rot + math.pi / 2) % math.pi - math.pi / 2)
    cx, cy, a, b = float(cx), float(cy), float(a), float(b)
    if kind == "ellipse":
        return Ellipse(center=(cx, cy), rotation=rot, a=a, b=b)
    return Lame(center=(cx, cy), rotation=rot, a=a, b=b, n=float(p[5]))


def _solve(kind: str, local: NDArray[np.float64], d: float, rmin: float, x0: NDArray[np.float64],
           n_samples: int, length_weight: float) -> NDArray[np.float64]:
    """SLSQP in normalised rectangle-frame units; returns [cx, cy, rot, a, b, n, t]."""
    # polar angles of points spread evenly around the starting shape (eccentric anomaly), so
    # an elongated curve's tight ends get as many samples as its long sides
    t = np.linspace(-math.pi, math.pi, n_samples, endpoint=False)
    g = np.arctan2(x0[4] * np.sin(t), x0[3] * np.cos(t))
    code = _k.ELLIPSE if kind == "ellipse" else _k.LAME
    cache: dict[bytes, tuple] = {}

    def ev(z):
        key = z.tobytes()
        if key not in cache:
            cp = np.array([code, z[0], z[1], z[2], z[3], z[4], z[5] if kind == "lame" else 2.0])
            r, r1, r2 = _polar_many(cp, g)
            x = z[0] + r * np.cos(g)
            y = z[1] + r * np.sin(g)
            q = r * r + r1 * r1
            kappa = (r * r + 2 * r1 * r1 - r * r2) / q ** 1.5
            dist = signed_distance(x, y, local)
            length = float(np.sum(np.sqrt(q)) * 2 * math.pi / n_samples)
            if len(cache) > 64:
                cache.clear()
            cache[key] = (dist, kappa, length)
        return cache[key]

    length0 = 2 * math.pi * math.hypot(x0[3], x0[4]) / math.sqrt(2)

    def objective(z):
        return z[6] + length_weight * ev(z)[2] / length0

    cons = [
        {"type": "ineq", "fun": lambda z: ev(z)[0] - d},             # dist >= D
        {"type": "ineq", "fun": lambda z: z[6] - (ev(z)[0] - d)},    # excess <= t
        {"type": "ineq", "fun": lambda z: 1.0 - rmin * ev(z)[1]},    # κ R_min <= 1
    ]
    big = 10.0 * (np.max(np.abs(local)) + d + rmin)
    bounds = [(-big, big), (-big, big), (-math.pi / 2, math.pi / 2), (1e-3, big), (1e-3, big),
              (2.0, N_MAX if kind == "lame" else 2.0), (0.0, big)]
    res = minimize(objective, x0, method="SLSQP", bounds=bounds, constraints=cons,
                   options={"maxiter": 300, "ftol": 1e-10})
    return np.asarray(res.x, dtype=float)


def fit_standoff_curve(
    vertices: NDArray[np.float64],
    standoff: float,
    min_radius: float,
    *,
    kinds: tuple[str, ...] = ("circle", "ellipse", "lame"),
    n_samples: int = 720,
    length_weight: float = 1e-3,
) -> FitResult:
    """Fit the standoff curve around a footprint (see the module docstring).

    Parameters
    ----------
    vertices : ndarray, shape (k, 2)
        Footprint polygon [m], simple (any orientation; a closing vertex is allowed).
    standoff : float
        Standoff distance D [m], > 0.
    min_radius : float
        Smallest admissible radius of curvature V/ω_max [m], >= 0.
    kinds : tuple of str
        Candidate curve types.
    n_samples : int
        Polar samples used inside the optimiser (the result is checked on 10^4).
    length_weight : float
        Weight of the normalised path length in the objective (tie-breaker).

    Returns
    -------
    FitResult
    """
    if not (math.isfinite(standoff) and standoff > 0):
        raise ValueError(f"standoff must be a finite number > 0 m, got {standoff!r}")
    if not (math.isfinite(min_radius) and min_radius >= 0):
        raise ValueError(f"min_radius (V/omega_max) must be a finite number >= 0 m, "
                         f"got {min_radius!r}")
    v = _ccw(vertices)
    circle = best_circle(v, standoff, min_radius)
    cands: dict[str, tuple[Curve, CurveMetrics]] = {
        "circle": (circle, curve_metrics(circle, v, standoff))}
    centre, ang, hl, hs = _rectangle_frame(v)
    scale = hl + standoff
    ca, sa = math.cos(ang), math.sin(ang)
    rel = v - centre
    local = np.column_stack((ca * rel[:, 0] + sa * rel[:, 1], -sa * rel[:, 0] + ca * rel[:, 1]))
    local = local / scale
    d, rmin = standoff / scale, min_radius / scale
    solved: dict[str, NDArray[np.float64]] = {}
    for kind in sorted(kinds, key=("circle", "ellipse", "lame").index):
        if kind == "circle":
            continue
        best: tuple[Curve, CurveMetrics] | None = None
        seeds = []
        for n0 in ((2.0,) if kind == "ellipse" else (2.5, 4.0, 8.0)):
            # the rectangle grown by D, scaled out so that it clears the rectangle's corners
            grow = 2.0 ** (1.0 / n0)
            a0 = (hl + standoff) / scale * grow
            b0 = (hs + standoff) / scale * grow
            seeds.append(np.array([0.0, 0.0, 0.0, a0, b0, n0, a0]))
        if kind == "lame" and "ellipse" in solved:  # from the fitted ellipse, a little squarer
            seeds.append(solved["ellipse"] * np.array([1, 1, 1, 1, 1, 1.1, 1]))
        for x0 in seeds:
            z = _solve(kind, local, d, rmin, x0, n_samples, length_weight)
            cand = _repair(_make(kind, z, centre, ang, scale), v, standoff, min_radius)
            if cand is None:
                continue
            m = curve_metrics(cand, v, standoff)
            if best is None or m.max_excess_m < best[1].max_excess_m - 1e-9:
                best = (cand, m)
                solved[kind] = z
        if best is not None:
            cands[kind] = best
    ok = {k: cm for k, cm in cands.items()
          if cm[1].min_distance_m >= standoff - 1e-6
          and cm[1].min_radius_of_curvature_m >= min_radius * (1 - 1e-6)}
    pool = ok or cands
    # prefer the simpler curve unless the richer one is better by more than 1 cm
    order = [k for k in ("circle", "ellipse", "lame") if k in pool]
    chosen = order[0]
    for k in order[1:]:
        if pool[k][1].max_excess_m < pool[chosen][1].max_excess_m - 0.01:
            chosen = k
    curve, metrics = pool[chosen]
    status = "ok" if ok else "constraints-violated"
    return FitResult(curve=curve, metrics=metrics, circle=circle,
                     circle_metrics=cands["circle"][1], candidates=cands, status=status)


def _repair(curve: Curve, v: NDArray[np.float64], standoff: float,
            min_radius: float) -> Curve | None:
    """Scale the curve about its centre until both constraints hold on 10^4 samples.

    Between the optimiser's samples the distance can dip below D and the radius of curvature
    below R_min by a little; scaling a and b by a common factor f > 1 scales the radius of
    curvature by f and moves every point outward. Returns None if the needed factor exceeds
    1.1 (the optimiser failed) or 20 rounds do not settle.
    """
    total = 1.0
    for _ in range(20):
        m = curve_metrics(curve, v, standoff)
        f_dist = 1.0 + max(standoff - m.min_distance_m, 0.0) / max(curve.params()[5], 1e-9)
        f_rad = min_radius / m.min_radius_of_curvature_m
        if m.min_distance_m >= standoff - 1e-6 and f_rad <= 1.0 + 1e-9:
            return curve
        f = max(f_dist + 1e-6, f_rad * (1 + 1e-7), 1.0 + 1e-7)
        total *= f
        if total > 1.1:
            return None
        p = curve.params()
        if isinstance(curve, Lame):
            curve = Lame(center=curve.center, rotation=curve.rotation, a=float(p[4] * f),
                         b=float(p[5] * f), n=curve.n)
        elif isinstance(curve, Ellipse):
            curve = Ellipse(center=curve.center, rotation=curve.rotation, a=float(p[4] * f),
                            b=float(p[5] * f))
        else:
            return None
    return None
