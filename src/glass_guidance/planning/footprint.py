"""Structure footprints from files: GeoJSON, WKT, CSV of vertices, point clouds.

Every reader returns a :class:`Footprint`: the polygon in local metres (x East, y North), the
footprint's convex hull, the structure's height if the file gives one, and
notes that say what was done to the input (a lon/lat projection, a convex hull). Bad input
raises a one-line ``ValueError`` naming the file and what is wrong.

Formats (chosen by the file's extension):

``.geojson`` / ``.json``
    A Polygon or MultiPolygon geometry, a Feature or a FeatureCollection of them (the union is
    taken). Coordinates are longitude/latitude (RFC 7946) unless the file has a top-level
    ``"crs": {"type": "name", "properties": {"name": "local"}}`` (local metres) or
    ``crs="local"`` is passed; lon/lat is projected to a local tangent plane (east, north,
    metres) at the footprint's centroid with pyproj. A ``height`` property [m] gives H.
``.wkt``
    A WKT Polygon or MultiPolygon in local metres.
``.csv`` with two columns
    Polygon vertices ``x, y`` [m] in order (an optional header row).
``.csv`` with three columns, ``.xyz``, ``.ply`` (ASCII)
    A point cloud ``x, y, z`` [m]: the footprint is the convex hull of (x, y), the height is
    ``max z − min z`` and the ground is ``min z``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Footprint", "read_footprint", "footprint_from_polygon", "require_geometry",
           "INSTALL_HINT", "LOCAL_CRS_NAMES"]

INSTALL_HINT = ('glass plan needs shapely and pyproj: pip install "glass-guidance[plan]" '
                '(or pip install shapely pyproj)')
#: ``crs`` names meaning "already local metres"
LOCAL_CRS_NAMES = ("local", "local-metres", "local-meters", "local_metres", "local_meters")


def require_geometry() -> None:
    """Raise ``ModuleNotFoundError`` with the install hint if shapely or pyproj is missing."""
    try:
        import pyproj  # noqa: F401
        import shapely  # noqa: F401
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(INSTALL_HINT) from exc


@dataclass
class Footprint:
    """A structure footprint in local metres.

    Attributes
    ----------
    polygon : shapely.geometry.Polygon
        The footprint (x East, y North) [m].
    hull : ndarray, shape (k, 2)
        Counter-clockwise vertices of the footprint's convex hull [m].
    convex : bool
        Whether the footprint was convex (else ``hull`` is its convex hull).
    height_m : float or None
        Structure height H [m], if the input gives it.
    ground_m : float
        Ground altitude [m] (0 unless a point cloud gives it).
    source : str
        Input description.
    projection : dict or None
        For lon/lat input: ``{"method", "lon0_deg", "lat0_deg"}``.
    notes : list of str
        What was done to the input, in words.
    """

    polygon: Any
    hull: NDArray[np.float64]
    convex: bool
    height_m: float | None
    ground_m: float = 0.0
    source: str = ""
    projection: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready description (vertices in metres)."""
        return {"source": self.source, "convex": self.convex,
                "vertices_m": np.asarray(self.polygon.exterior.coords)[:-1].tolist(),
                "hull_vertices_m": self.hull.tolist(), "height_m": self.height_m,
                "ground_m": self.ground_m, "area_m2": float(self.polygon.area),
                "projection": self.projection, "notes": list(self.notes)}


def footprint_from_polygon(polygon: Any, source: str, height: float | None = None,
                           ground: float = 0.0, projection: dict[str, Any] | None = None,
                           notes: list[str] | None = None) -> Footprint:
    """Validate a shapely polygon and build a :class:`Footprint` (convex hull if needed)."""
    from shapely.geometry import MultiPolygon, Polygon
    from shapely.validation import explain_validity

    notes = list(notes or [])
    if polygon is None or polygon.is_empty:
        raise ValueError(f"{source}: the footprint is empty")
    if not polygon.is_valid:
        raise ValueError(f"{source}: invalid footprint polygon ({explain_validity(polygon)}; "
                         "e.g. self-intersecting)")
    if isinstance(polygon, MultiPolygon):
        parts = len(polygon.geoms)
        polygon = polygon.convex_hull
        notes.append(f"the footprint has {parts} parts: their convex hull is used")
    if not isinstance(polygon, Polygon) or polygon.area <= 0:
        raise ValueError(f"{source}: the footprint has no area (degenerate polygon)")
    coords = np.asarray(polygon.exterior.coords, dtype=float)
    if not np.all(np.isfinite(coords)):
        raise ValueError(f"{source}: the footprint has non-finite coordinates")
    if len(polygon.interiors):
        notes.append("holes in the footprint are ignored")
        polygon = Polygon(polygon.exterior)
    hull_poly = polygon.convex_hull
    convex = hull_poly.area - polygon.area <= 1e-9 * hull_poly.area
    if not convex:
        notes.append(f"the footprint is not convex: the standoff curves (convex) enclose its "
                     f"convex hull (area {hull_poly.area:.1f} m^2 vs {polygon.area:.1f} m^2); "
                     "the fit keeps and reports the distance to the footprint itself")
    hull = np.asarray(hull_poly.exterior.coords, dtype=float)[:-1]
    area2 = np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
    if area2 < 0:
        hull = hull[::-1]
    if height is not None and not (math.isfinite(height) and height > 0):
        raise ValueError(f"{source}: height must be a finite number > 0 m, got {height!r}")
    return Footprint(polygon=polygon, hull=hull, convex=bool(convex), height_m=height,
                     ground_m=ground, source=source, projection=projection, notes=notes)


def read_footprint(path: str | Path, crs: str = "auto") -> Footprint:
    """Read a footprint file (format by extension, see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.
    crs : {"auto", "lonlat", "local"}
        GeoJSON coordinates: ``auto`` follows the file (lon/lat unless it declares a local
        ``crs``); other formats are always local metres.
    """
    require_geometry()
    path = Path(path)
    if crs not in ("auto", "lonlat", "local"):
        raise ValueError(f"--crs must be auto, lonlat or local, got {crs!r}")
    if not path.is_file():
        raise ValueError(f"footprint {path}: no such file")
    ext = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8", errors="strict" if ext != ".ply" else "replace")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"footprint {path}: cannot read ({exc})") from None
    if ext in (".geojson", ".json"):
        return _read_geojson(text, str(path), crs)
    if ext == ".wkt":
        return _read_wkt(text, str(path))
    if ext in (".csv", ".xyz", ".txt"):
        return _read_table(text, str(path), ext)
    if ext == ".ply":
        return _cloud(_ply_points(text, str(path)), str(path))
    raise ValueError(f"footprint {path}: unknown format {ext!r} (use .geojson, .json, .wkt, "
                     ".csv, .xyz or .ply)")


def _read_wkt(text: str, source: str) -> Footprint:
    import shapely.wkt
    from shapely.errors import ShapelyError

    try:
        geom = shapely.wkt.loads(text.strip())
    except (ShapelyError, ValueError) as exc:
        raise ValueError(f"{source}: not valid WKT ({str(exc).splitlines()[0]})") from None
    if geom.geom_type not in ("Polygon", "MultiPolygon"):
        raise ValueError(f"{source}: expected a WKT Polygon or MultiPolygon, got "
                         f"{geom.geom_type}")
    return footprint_from_polygon(geom, source)


def _rows(text: str, source: str) -> NDArray[np.float64]:
    rows: list[list[float]] = []
    for i, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = [p for p in line.replace(",", " ").replace(";", " ").split() if p]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if not rows:
                continue  # a header row
            raise ValueError(f"{source}: line {i}: not numbers: {line[:60]!r}") from None
        if rows and len(vals) != len(rows[0]):
            raise ValueError(f"{source}: line {i}: {len(vals)} columns, expected "
                             f"{len(rows[0])}")
        rows.append(vals)
    if not rows:
        raise ValueError(f"{source}: no numeric rows")
    arr = np.asarray(rows, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{source}: non-finite values")
    return arr


def _read_table(text: str, source: str, ext: str) -> Footprint:
    from shapely.geometry import Polygon

    arr = _rows(text, source)
    cols = arr.shape[1]
    if ext == ".xyz" or cols == 3:
        if cols != 3:
            raise ValueError(f"{source}: a point cloud needs 3 columns x, y, z, got {cols}")
        return _cloud(arr, source)
    if cols != 2:
        raise ValueError(f"{source}: a vertex CSV needs 2 columns x, y (or 3 for a point "
                         f"cloud), got {cols}")
    if arr.shape[0] < 3:
        raise ValueError(f"{source}: a polygon needs at least 3 vertices, got {arr.shape[0]}")
    return footprint_from_polygon(Polygon(arr), source)


def _cloud(arr: NDArray[np.float64], source: str) -> Footprint:
    """Footprint of an (N, 3) point cloud: convex hull in plan, height from z."""
    from shapely.geometry import MultiPoint

    if arr.shape[0] < 3:
        raise ValueError(f"{source}: a point cloud needs at least 3 points, got {arr.shape[0]}")
    hull = MultiPoint(arr[:, :2]).convex_hull
    if hull.geom_type != "Polygon" or hull.area <= 0:
        raise ValueError(f"{source}: the points are collinear in plan (no footprint)")
    zmin, zmax = float(arr[:, 2].min()), float(arr[:, 2].max())
    height = zmax - zmin if zmax > zmin else None
    notes = [f"point cloud of {arr.shape[0]} points: footprint = convex hull in plan, "
             f"height = max z - min z = {zmax - zmin:.2f} m, ground at z = {zmin:.2f} m"]
    return footprint_from_polygon(hull, source, height=height, ground=zmin, notes=notes)


def _ply_points(text: str, source: str) -> NDArray[np.float64]:
    """x, y, z of the vertices of an ASCII PLY file."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != "ply":
        raise ValueError(f"{source}: not a PLY file (no 'ply' magic line)")
    count, props, fmt, in_vertex, end = None, [], None, False, None
    for i, line in enumerate(lines[1:], 1):
        w = line.split()
        if not w:
            continue
        if w[0] == "format":
            fmt = w[1] if len(w) > 1 else None
        elif w[0] == "element":
            in_vertex = len(w) > 2 and w[1] == "vertex"
            if in_vertex:
                count = int(w[2]) if w[2].isdigit() else None
        elif w[0] == "property" and in_vertex:
            props.append(w[-1])
        elif w[0] == "end_header":
            end = i
            break
    if fmt != "ascii":
        raise ValueError(f"{source}: only ASCII PLY is read (format {fmt}); convert it or use "
                         ".xyz")
    if end is None or count is None or not {"x", "y", "z"} <= set(props):
        raise ValueError(f"{source}: PLY header needs a vertex element with x, y, z")
    ix = [props.index(c) for c in ("x", "y", "z")]
    body = lines[end + 1:end + 1 + count]
    if len(body) < count:
        raise ValueError(f"{source}: PLY declares {count} vertices, has {len(body)}")
    try:
        arr = np.array([[float(v) for v in ln.split()[:len(props)]] for ln in body])
    except ValueError:
        raise ValueError(f"{source}: PLY vertex rows are not numbers") from None
    if arr.ndim != 2 or arr.shape[1] != len(props):
        raise ValueError(f"{source}: PLY vertex rows need {len(props)} values")
    arr = arr[:, ix]
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{source}: non-finite values")
    return arr


def _geojson_polygons(obj: Any, source: str) -> tuple[list[Any], float | None]:
    """Polygons and the height property from a GeoJSON object."""
    if not isinstance(obj, dict) or "type" not in obj:
        raise ValueError(f"{source}: not a GeoJSON object")
    kind = obj["type"]
    if kind == "FeatureCollection":
        polys, heights = [], []
        for feat in obj.get("features") or []:
            p, h = _geojson_polygons(feat, source)
            polys += p
            if h is not None:
                heights.append(h)
        return polys, (max(heights) if heights else None)
    if kind == "Feature":
        props = obj.get("properties") or {}
        h = props.get("height")
        if h is not None and not isinstance(h, (int, float)):
            raise ValueError(f"{source}: properties.height must be a number [m], got {h!r}")
        geom = obj.get("geometry")
        if geom is None:
            raise ValueError(f"{source}: a Feature has no geometry")
        return _geojson_polygons(geom, source)[0], (None if h is None else float(h))
    if kind in ("Polygon", "MultiPolygon"):
        from shapely.geometry import shape

        try:
            return [shape(obj)], None
        except (ValueError, TypeError, IndexError, AttributeError) as exc:
            raise ValueError(f"{source}: bad {kind} coordinates ({exc})") from None
    raise ValueError(f"{source}: expected a Polygon or MultiPolygon, got {kind}")


def _local_crs(obj: Any) -> bool:
    crs = obj.get("crs") if isinstance(obj, dict) else None
    if not isinstance(crs, dict):
        return False
    name = str((crs.get("properties") or {}).get("name", "")).lower()
    return name in LOCAL_CRS_NAMES


def _read_geojson(text: str, source: str, crs: str) -> Footprint:
    import shapely
    from shapely.geometry import MultiPolygon
    from shapely.ops import unary_union

    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    polys, height = _geojson_polygons(obj, source)
    if not polys:
        raise ValueError(f"{source}: no Polygon in the GeoJSON")
    for p in polys:
        if not p.is_valid:
            from shapely.validation import explain_validity
            raise ValueError(f"{source}: invalid footprint polygon ({explain_validity(p)}; "
                             "e.g. self-intersecting)")
    geom = polys[0] if len(polys) == 1 else unary_union(polys)
    if isinstance(geom, MultiPolygon) and len(geom.geoms) == 1:
        geom = geom.geoms[0]
    lonlat = crs == "lonlat" or (crs == "auto" and not _local_crs(obj))
    notes: list[str] = []
    projection = None
    if lonlat:
        minx, miny, maxx, maxy = geom.bounds
        if not (-180 <= minx <= maxx <= 180 and -90 <= miny <= maxy <= 90):
            raise ValueError(f"{source}: coordinates are not longitude/latitude (out of range); "
                             'declare local metres with "crs": {"type": "name", "properties": '
                             '{"name": "local"}} or --crs local')
        c = geom.centroid
        lon0, lat0 = float(c.x), float(c.y)
        geom = shapely.transform(geom, _tangent_plane(lon0, lat0))
        projection = {"method": "WGS84 lon/lat -> local tangent plane (east, north) [m], "
                                "pyproj cart + topocentric at the centroid, ellipsoidal height 0",
                      "lon0_deg": lon0, "lat0_deg": lat0}
        notes.append(f"GeoJSON lon/lat projected to a local tangent plane (x east, y north, "
                     f"metres) about lon {lon0:.7f}, lat {lat0:.7f} with pyproj")
    return footprint_from_polygon(geom, source, height=height, projection=projection,
                                  notes=notes)


def _tangent_plane(lon0: float, lat0: float) -> Callable[[NDArray[np.float64]],
                                                          NDArray[np.float64]]:
    """Map (N, 2) WGS84 (lon, lat) [deg] to local (east, north) [m] about (lon0, lat0) at
    ellipsoidal height 0 (pyproj: geodetic -> ECEF -> topocentric)."""
    from pyproj import Transformer

    pipe = ("+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step +proj=cart "
            "+ellps=WGS84 +step +proj=topocentric "
            f"+ellps=WGS84 +lon_0={lon0!r} +lat_0={lat0!r} +h_0=0")
    t = Transformer.from_pipeline(pipe)

    def forward(lonlat: NDArray[np.float64]) -> NDArray[np.float64]:
        e, n, _u = t.transform(lonlat[:, 0], lonlat[:, 1], np.zeros(len(lonlat)))
        return np.column_stack((e, n))

    return forward
