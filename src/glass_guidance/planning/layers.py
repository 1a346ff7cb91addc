"""Inspection layers: the altitudes at which the standoff curve is flown.

Two ways to choose them:

* explicitly, ``z0:z1:dz`` (metres above the ground): z0, z0 + dz, ... up to z1 inclusive;
* from the camera: with a vertical field of view ``vfov`` [rad] at standoff D [m], an image
  covers ``h = 2 D tan(vfov/2)`` of facade height. Consecutive images overlap by the fraction
  ``o`` when the layers are at most ``h (1 − o)`` apart. The first layer is at h/2 (its image
  reaches the ground), the last at ``H − h/2`` (its image reaches the top of the structure, H),
  with equal spacing no larger than ``h (1 − o)``; a structure lower than h gets one layer at
  H/2.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["parse_layers", "camera_layers", "image_height", "MAX_LAYERS"]

#: most layers a plan may have
MAX_LAYERS = 500


def parse_layers(text: str) -> list[float]:
    """Altitudes [m] from ``"z0:z1:dz"`` (z1 included when reached to within 1e-9 dz).

    Raises
    ------
    ValueError
        One line naming ``--layers`` when the text is malformed, z0 < 0, z1 < z0, dz <= 0 or
        there would be more than :data:`MAX_LAYERS` layers.
    """
    parts = str(text).split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        z0, z1, dz = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--layers must be z0:z1:dz in metres, got {text!r}") from None
    if not all(math.isfinite(v) for v in (z0, z1, dz)):
        raise ValueError(f"--layers: values must be finite, got {text!r}")
    if z0 < 0 or z1 < z0 or dz <= 0:
        raise ValueError(f"--layers: need 0 <= z0 <= z1 and dz > 0, got {text!r}")
    count = int(math.floor((z1 - z0) / dz + 1e-9)) + 1
    if count > MAX_LAYERS:
        raise ValueError(f"--layers: {count} layers, at most {MAX_LAYERS}")
    return [float(z0 + i * dz) for i in range(count)]


def image_height(standoff: float, vfov: float) -> float:
    """Facade height [m] seen by a camera of vertical field of view ``vfov`` [rad] at
    distance ``standoff`` [m]: ``2 D tan(vfov/2)``."""
    return 2.0 * standoff * math.tan(vfov / 2.0)


def camera_layers(height: float, standoff: float, vfov: float, overlap: float) -> list[float]:
    """Altitudes [m] so that images at standoff D cover [0, H] with the given overlap.

    Parameters
    ----------
    height : float
        Structure height H [m], > 0.
    standoff : float
        Standoff D [m], > 0.
    vfov : float
        Camera vertical field of view [rad], in (0, π).
    overlap : float
        Required overlap fraction of consecutive images, in [0, 1).
    """
    if not (math.isfinite(height) and height > 0):
        raise ValueError(f"structure height must be a finite number > 0 m, got {height!r}")
    if not (0 < vfov < math.pi):
        raise ValueError(f"--camera-vfov must be in (0, 180) degrees, got "
                         f"{math.degrees(vfov)!r}")
    if not (0 <= overlap < 1):
        raise ValueError(f"--overlap must be in [0, 1), got {overlap!r}")
    h = image_height(standoff, vfov)
    if height <= h:
        return [height / 2.0]
    step = h * (1.0 - overlap)
    count = int(math.ceil((height - h) / step - 1e-9)) + 1
    if count > MAX_LAYERS:
        raise ValueError(f"camera layers: {count} layers, at most {MAX_LAYERS}")
    return [float(z) for z in np.linspace(h / 2.0, height - h / 2.0, count)]
