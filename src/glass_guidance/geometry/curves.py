"""Standoff curves: circle, ellipse and Lamé superellipse in polar form about a centre.

Conventions: math frame (x right, y up), polar angle gamma measured CCW from +x about the
curve centre, radians; lengths in metres. ``r(gamma)`` is the curve's range at LOS angle gamma,
and the standoff error of a point at range ``d`` is ``e = d - r(gamma)`` (positive outside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.limits import MAX_LENGTH
from glass_guidance.core.plugin import Registry, check_params, param
from glass_guidance.geometry import kernels as _k

__all__ = ["Curve", "CURVES", "Circle", "Ellipse", "Lame", "curve_from_params", "MAX_LENGTH",
           "MIN_LENGTH"]

#: smallest radius or semi-axis [m] (1 mm: squares stay far from underflow and the ratio of the
#: semi-axes below 1e10)
MIN_LENGTH = 1e-3


#: standoff curves by name (``[curve] type = ...``)
CURVES: Registry[Curve] = Registry("curve type")


@dataclass(frozen=True)
class Curve:
    """Base class of closed, star-shaped standoff curves ``d = r(gamma)``.

    Subclasses only fill :meth:`params`; every evaluation goes through the compiled kernel
    :func:`glass_guidance.geometry.kernels.curve_polar`, the same one the simulator uses.
    """

    center: tuple[float, float] = param((0.0, 0.0), unit="m", length=2, ge=-MAX_LENGTH,
                                        le=MAX_LENGTH, doc="centre (x, y) of the curve")
    rotation: float = param(0.0, unit="rad", scenario_deg=True,
                            doc="rotation of the curve's axes, CCW")

    name: ClassVar[str] = "curve"
    #: names of the entries of :meth:`params` (the kernels' ``cp``), in order
    packed_layout: ClassVar[tuple[str, ...]] = ("kind", "cx", "cy", "rotation", "a", "b", "n")

    def __post_init__(self) -> None:
        check_params(self)

    def params(self) -> NDArray[np.float64]:
        """Packed parameter vector ``[kind, cx, cy, rotation, a, b, n]`` for compiled kernels."""
        raise NotImplementedError

    # ------------------------------------------------------------------ evaluation
    def radius_derivatives(
        self, gamma: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return ``r(γ)``, ``r'(γ)`` [m/rad] and ``r''(γ)`` [m/rad²] in closed form.

        Parameters
        ----------
        gamma : array_like
            Polar (line-of-sight) angle about the centre, radians, CCW from +x.
        """
        g = np.asarray(gamma, dtype=float)
        cp = self.params()
        flat = g.ravel()
        out = np.empty((3, flat.size))
        for i, gi in enumerate(flat):
            out[:, i] = _k.curve_polar(cp, gi)
        return tuple(o.reshape(g.shape) for o in out)  # type: ignore[return-value]

    def r(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Curve range r(γ) [m] at polar angle ``gamma`` [rad]."""
        return self.radius_derivatives(gamma)[0]

    def dr(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """First derivative r'(γ) [m/rad]."""
        return self.radius_derivatives(gamma)[1]

    def d2r(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Second derivative r''(γ) [m/rad²]."""
        return self.radius_derivatives(gamma)[2]

    def points(self, n: int = 721) -> NDArray[np.float64]:
        """``n`` points (x, y) [m] on the curve, shape (n, 2), γ uniformly spaced over 2π."""
        g = np.linspace(-math.pi, math.pi, n)
        r = self.r(g)
        return np.column_stack(
            (self.center[0] + r * np.cos(g), self.center[1] + r * np.sin(g))
        )

    def curvature(self, gamma: ArrayLike) -> NDArray[np.float64]:
        """Signed curvature [1/m] of the curve at ``gamma`` (positive: convex, centre inside).

        ``κ = (r² + 2r'² − r r'') / (r² + r'²)^{3/2}``.
        """
        r, r1, r2 = self.radius_derivatives(gamma)
        return (r * r + 2 * r1 * r1 - r * r2) / (r * r + r1 * r1) ** 1.5

    def error(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Standoff error ``e = d − r(γ)`` [m] of points (x, y); positive outside."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        px = x - self.center[0]
        py = y - self.center[1]
        return np.hypot(px, py) - self.r(np.arctan2(py, px))

    def at_centre(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.bool_]:
        """Whether points (x, y) [m] are at the centre: range ``d <= CENTRE_FRACTION · r(γ)``.

        There (:data:`~glass_guidance.geometry.kernels.CENTRE_FRACTION` = 1e-6 of the curve's
        range) the LOS angle and γ̇ = V sin λ / d are unresolvable: the simulator stops a run
        as ``reached-centre``, a start there is rejected and a law's command is NaN.
        """
        px, py = np.broadcast_arrays(np.asarray(x, dtype=float) - self.center[0],
                                     np.asarray(y, dtype=float) - self.center[1])
        d = np.hypot(px, py)
        cp = self.params()
        # r(γ) <= hypot(a, b) for every curve kind: only candidates need r(γ)
        with np.errstate(invalid="ignore"):
            near = d <= _k.CENTRE_FRACTION * math.hypot(cp[4], cp[5])
        out = np.zeros(d.shape, dtype=bool)
        if np.any(near):
            out[near] = d[near] <= _k.CENTRE_FRACTION * self.r(np.arctan2(py[near], px[near]))
        return out


@CURVES.register
@dataclass(frozen=True)
class Circle(Curve):
    """Circle of ``radius`` [m] about ``center``."""

    radius: float = param(1.0, unit="m", ge=MIN_LENGTH, le=MAX_LENGTH, required=True,
                          doc="radius r_d")

    name: ClassVar[str] = "circle"

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        r = float(self.radius)
        return np.array([_k.CIRCLE, *map(float, self.center), float(self.rotation), r, r, 2.0])


@CURVES.register
@dataclass(frozen=True)
class Ellipse(Curve):
    """Ellipse with semi-axis ``a`` [m] along its x axis and ``b`` [m] along its y axis.

    ``rotation`` [rad, CCW] turns the curve's axes about ``center``.
    """

    a: float = param(1.0, unit="m", ge=MIN_LENGTH, le=MAX_LENGTH, required=True,
                     doc="semi-axis along the curve's x axis")
    b: float = param(1.0, unit="m", ge=MIN_LENGTH, le=MAX_LENGTH, required=True,
                     doc="semi-axis along the curve's y axis")

    name: ClassVar[str] = "ellipse"

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array(
            [_k.ELLIPSE, *map(float, self.center), float(self.rotation), self.a, self.b, 2.0]
        )


@CURVES.register
@dataclass(frozen=True)
class Lame(Curve):
    """Lamé superellipse ``|x/a|^n + |y/b|^n = 1`` with exponent ``n >= 2``.

    ``a``, ``b`` are the semi-axes [m] along the curve's own axes; ``rotation`` [rad, CCW].
    For n >= 2 the polar form ``r = (|cos θ/a|^n + |sin θ/b|^n)^(-1/n)`` is twice
    differentiable, so r'' exists in closed form everywhere. It is evaluated factored by its
    larger term, so every finite n is exact to a few ulp (no underflow of the powers); as n grows
    the curve tends to the rectangle |x| = a, |y| = b, whose corners it rounds over an angle
    ~1/n, with r'' ~ n there.
    """

    a: float = param(1.0, unit="m", ge=MIN_LENGTH, le=MAX_LENGTH, required=True,
                     doc="semi-axis along the curve's x axis")
    b: float = param(1.0, unit="m", ge=MIN_LENGTH, le=MAX_LENGTH, required=True,
                     doc="semi-axis along the curve's y axis")
    n: float = param(4.0, ge=2, required=True, doc="exponent n >= 2")

    name: ClassVar[str] = "lame"

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array(
            [_k.LAME, *map(float, self.center), float(self.rotation), self.a, self.b, self.n]
        )


def curve_from_params(cp: ArrayLike) -> Curve:
    """Rebuild a :class:`Curve` from its packed parameter vector."""
    cp = np.asarray(cp, dtype=float)
    kind = int(cp[0])
    center = (float(cp[1]), float(cp[2]))
    if kind == _k.CIRCLE:
        return Circle(center=center, rotation=float(cp[3]), radius=float(cp[4]))
    if kind == _k.ELLIPSE:
        return Ellipse(center=center, rotation=float(cp[3]), a=float(cp[4]), b=float(cp[5]))
    if kind == _k.LAME:
        return Lame(center=center, rotation=float(cp[3]), a=float(cp[4]), b=float(cp[5]),
                    n=float(cp[6]))
    raise ValueError(f"unknown curve kind {kind}")
