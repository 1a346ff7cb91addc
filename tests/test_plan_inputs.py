"""Footprint readers (GeoJSON local and lon/lat, WKT, CSV, point clouds), layers, and their
one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("shapely")
pyproj = pytest.importorskip("pyproj")

from glass_guidance.planning.footprint import read_footprint  # noqa: E402
from glass_guidance.planning.layers import (  # noqa: E402
    camera_layers,
    image_height,
    parse_layers,
)

RECT = [[-20.0, -10.0], [20.0, -10.0], [20.0, 10.0], [-20.0, 10.0], [-20.0, -10.0]]
LOCAL = {"type": "name", "properties": {"name": "local"}}


def _geojson(path, coords, crs=None, height=None, kind="Polygon"):
    feat = {"type": "Feature", "properties": {} if height is None else {"height": height},
            "geometry": {"type": kind, "coordinates": coords}}
    obj = {"type": "FeatureCollection", "features": [feat]}
    if crs is not None:
        obj["crs"] = crs
    path.write_text(json.dumps(obj))
    return path


def _lonlat(lon0, lat0, east_north):
    """Inverse of a local tangent plane by an independent route: geodesic forward problem."""
    geod = pyproj.Geod(ellps="WGS84")
    out = []
    for e, n in east_north:
        az = math.degrees(math.atan2(e, n))
        lon, lat, _ = geod.fwd(lon0, lat0, az, math.hypot(e, n))
        out.append([lon, lat])
    return out


def test_geojson_local_metres(tmp_path):
    fp = read_footprint(_geojson(tmp_path / "b.geojson", [RECT], crs=LOCAL, height=24.0))
    assert fp.polygon.area == pytest.approx(800.0)
    assert fp.height_m == 24.0 and fp.convex and fp.projection is None
    assert not any("lon/lat" in n for n in fp.notes)


def test_geojson_lonlat_projected_to_tangent_plane(tmp_path):
    lon0, lat0 = 10.75, 59.91
    th = math.radians(30.0)
    local = [(x * math.cos(th) - y * math.sin(th), x * math.sin(th) + y * math.cos(th))
             for x, y in RECT]
    fp = read_footprint(_geojson(tmp_path / "b.geojson", [_lonlat(lon0, lat0, local)]))
    assert fp.projection is not None and "tangent plane" in fp.notes[0]
    xy = np.asarray(fp.polygon.exterior.coords)
    sides = np.hypot(*np.diff(xy, axis=0).T)
    assert sides[:4] == pytest.approx([40.0, 20.0, 40.0, 20.0], abs=0.01)
    assert fp.polygon.area == pytest.approx(800.0, rel=1e-4)
    # east/north axes: the long side points 30 degrees north of east
    d = xy[1] - xy[0]
    assert math.degrees(math.atan2(d[1], d[0])) == pytest.approx(30.0, abs=0.01)
    # projected about the centroid: the footprint is centred near the origin
    assert np.allclose(xy[:4].mean(axis=0), 0.0, atol=0.01)


def test_geojson_explicit_crs_overrides(tmp_path):
    p = _geojson(tmp_path / "b.geojson", [RECT])
    fp = read_footprint(p, crs="local")
    assert fp.polygon.area == pytest.approx(800.0)
    big = _geojson(tmp_path / "c.geojson", [[[x * 10, y * 10] for x, y in RECT]])
    with pytest.raises(ValueError, match="not longitude/latitude"):
        read_footprint(big)


def test_wkt_and_vertex_csv(tmp_path):
    (tmp_path / "f.wkt").write_text("POLYGON ((0 0, 40 0, 40 15, 15 15, 15 35, 0 35, 0 0))")
    fp = read_footprint(tmp_path / "f.wkt")
    assert not fp.convex and any("not convex" in n for n in fp.notes)
    assert fp.polygon.area == pytest.approx(40 * 15 + 15 * 20)
    assert len(fp.hull) == 5
    (tmp_path / "v.csv").write_text("x,y\n0,0\n40,0\n40,20\n0,20\n")
    assert read_footprint(tmp_path / "v.csv").polygon.area == pytest.approx(800.0)


def test_point_cloud_hull_and_height(tmp_path):
    rng = np.random.default_rng(1)
    pts = np.column_stack((rng.uniform(-20, 20, 400), rng.uniform(-10, 10, 400),
                           rng.uniform(3.0, 27.0, 400)))
    corners = np.array([[-20, -10, 3.0], [20, -10, 27.0], [20, 10, 5.0], [-20, 10, 4.0]])
    pts = np.vstack([pts, corners])
    np.savetxt(tmp_path / "c.xyz", pts)
    fp = read_footprint(tmp_path / "c.xyz")
    assert fp.polygon.area == pytest.approx(800.0)
    assert fp.height_m == pytest.approx(24.0) and fp.ground_m == pytest.approx(3.0)
    np.savetxt(tmp_path / "c.csv", pts, delimiter=",", header="x,y,z", comments="")
    assert read_footprint(tmp_path / "c.csv").height_m == pytest.approx(24.0)


@pytest.mark.parametrize("name, text, match", [
    ("e.geojson", json.dumps({"type": "FeatureCollection", "features": []}), "no Polygon"),
    ("s.wkt", "POLYGON ((0 0, 10 10, 10 0, 0 10, 0 0))", "self-intersecting"),
    ("p.xyz", "0 0 1\n1 1 2\n", "at least 3 points"),
    ("l.xyz", "0 0 1\n1 1 2\n2 2 3\n", "collinear"),
    ("b.json", "{not json", "not valid JSON"),
    ("b.wkt", "POLYGON ((0 0, 1", "not valid WKT"),
    ("p.wkt", "POINT (1 2)", "expected a WKT Polygon"),
    ("v.csv", "0,0\n1,1\n", "at least 3 vertices"),
    ("f.shp", "x", "unknown format"),
])
def test_bad_inputs_are_one_line_errors_naming_the_file(tmp_path, name, text, match):
    (tmp_path / name).write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        read_footprint(tmp_path / name)
    assert name in str(err.value) and "\n" not in str(err.value)


def test_parse_layers():
    assert parse_layers("5:20:5") == [5.0, 10.0, 15.0, 20.0]
    assert parse_layers("2:2:1") == [2.0]
    for bad in ("5:20", "a:b:c", "5:1:1", "0:10:0", "-1:5:1"):
        with pytest.raises(ValueError, match="--layers"):
            parse_layers(bad)


@pytest.mark.parametrize("height, vfov, overlap", [(24.0, 60.0, 0.3), (50.0, 45.0, 0.5),
                                                   (13.0, 60.0, 0.0), (80.0, 30.0, 0.3)])
def test_camera_layers_cover_the_facade_with_the_overlap(height, vfov, overlap):
    d = 10.0
    h = image_height(d, math.radians(vfov))
    z = np.asarray(camera_layers(height, d, math.radians(vfov), overlap))
    lo, hi = z - h / 2, z + h / 2
    assert lo[0] == pytest.approx(0.0) and hi[-1] == pytest.approx(height)
    if z.size > 1:
        shared = hi[:-1] - lo[1:]          # vertical overlap of consecutive images [m]
        assert np.all(shared >= overlap * h - 1e-9)
        # and no more layers than needed: one fewer could not keep the overlap
        fewer = (height - h) / (z.size - 2) if z.size > 2 else math.inf
        assert fewer > h * (1 - overlap) - 1e-9


def test_camera_layers_short_structure():
    assert camera_layers(5.0, 10.0, math.radians(60.0), 0.3) == [2.5]
    with pytest.raises(ValueError, match="overlap"):
        camera_layers(20.0, 10.0, 1.0, 1.0)


def test_ascii_ply_point_cloud(tmp_path):
    pts = [(-20, -10, 1.0), (20, -10, 2.0), (20, 10, 13.0), (-20, 10, 4.0), (0, 0, 7.0)]
    head = ["ply", "format ascii 1.0", f"element vertex {len(pts)}", "property float x",
            "property float y", "property float z", "property uchar red", "element face 0",
            "property list uchar int vertex_indices", "end_header"]
    body = [f"{x} {y} {z} 200" for x, y, z in pts]
    (tmp_path / "c.ply").write_text("\n".join(head + body) + "\n")
    fp = read_footprint(tmp_path / "c.ply")
    assert fp.polygon.area == pytest.approx(800.0)
    assert fp.height_m == pytest.approx(12.0) and fp.ground_m == pytest.approx(1.0)
    (tmp_path / "b.ply").write_text("ply\nformat binary_little_endian 1.0\nend_header\n")
    with pytest.raises(ValueError, match="only ASCII PLY"):
        read_footprint(tmp_path / "b.ply")
