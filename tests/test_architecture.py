"""The tree shows the layers: no import cycle, plug-ins declared once and found by name."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest
import tomli_w

import glass_guidance
from glass_guidance.core.plugin import param_fields
from glass_guidance.geometry import CURVES
from glass_guidance.io.scenario import load_scenario, parse_scenario
from glass_guidance.laws import LAWS
from glass_guidance.sweep import parse_sweep
from glass_guidance.sweep.expand import apply_overrides, build_scenario, run_inputs
from glass_guidance.vehicles import VEHICLES

PKG = Path(glass_guidance.__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PKG.rglob("*.py")}


def _imports(path: Path, modules: set[str]) -> set[str]:
    """Project modules imported anywhere in ``path`` (module level or inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # ``from pkg import submodule`` imports the submodule; ``from mod import name``, mod
            subs = [f"{node.module}.{a.name}" for a in node.names]
            names = [s for s in subs if s in modules] or [node.module]
        else:
            continue
        out |= {n for n in names if n in modules}
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    mods = _modules()
    graph = {m: _imports(p, set(mods)) - {m} for m, p in mods.items()}
    assert _cycles(graph) == []


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c"]]


#: layers that must reach plug-ins through the registries only
INFRASTRUCTURE = ("core", "io", "sim", "sweep", "run", "cli", "compare", "plots")


def test_infrastructure_never_names_a_concrete_plugin_class():
    from glass_guidance.sim.external import FLIGHT_MODULES

    classes = {cls.__name__ for reg in (LAWS, VEHICLES, CURVES) for _, cls in reg.items()}
    offenders = []
    for name, path in _modules().items():
        if name in FLIGHT_MODULES:
            continue  # an external vehicle's own flight module (part of that plug-in)
        if name.split(".")[1:2] and name.split(".")[1] in INFRASTRUCTURE:
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Name) and node.id in classes:
                    offenders.append(f"{name}: {node.id}")
                if isinstance(node, ast.alias) and node.name in classes:
                    offenders.append(f"{name}: imports {node.name}")
    assert offenders == []


def test_the_layout_shows_the_layers():
    top = {p.name for p in PKG.iterdir() if p.suffix == ".py"}
    assert top == {"__init__.py"}, "loose top-level modules belong in their layer's package"
    for pkg in ("core", "geometry", "laws", "vehicles", "sim", "analysis", "io", "plots", "run",
                "cli", "sweep", "compare", "reproduce"):
        assert (PKG / pkg / "__init__.py").exists(), pkg


# ----------------------------------------------------------------------------- round trips
_BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass"},
    "vehicle": {"model": "kinematic"},
    "initial": {"position": [450.0, -250.0]},
    "run": {"t_final": 10.0, "tube": 0.5},
}


def _base_for(law: str = "glass", vehicle: str = "kinematic") -> dict:
    data = {k: dict(v) for k, v in _BASE.items()}
    data["guidance"] = {"law": law}
    data["vehicle"] = {"model": vehicle}
    vcls = VEHICLES[vehicle]
    if vcls.position_dim == 3:
        data["initial"] = {"position": [450.0, -250.0, 10.0]}
    return data


def _perturbed(pf) -> object | None:
    """A valid value other than the default for a scalar parameter (None: none obvious)."""
    d = pf.default
    if pf.info.choices is not None:
        other = [c for c in pf.info.choices if c != d]
        return other[0] if other else None
    if isinstance(d, bool):
        return not d
    if isinstance(d, float) and math.isfinite(d):
        return d * 1.25 if d != 0 else 0.5
    return None


def _scenario_key(pf) -> str:
    return f"{pf.name}_deg" if pf.info.scenario_deg else pf.name


def _roundtrip(tmp_path: Path, data: dict) -> None:
    scn = parse_scenario(data, "s.toml")
    f = tmp_path / "s.toml"
    f.write_text(tomli_w.dumps(scn.to_dict()))
    again = load_scenario(f)
    assert again.to_dict() == scn.to_dict()
    law, veh = scn.build()
    law2, veh2 = again.build()
    assert law == law2 and veh == veh2


def _sweep_field_reaches_object(data: dict, section: str, pf, obj_of) -> bool:
    value = _perturbed(pf)
    if value is None:
        return False
    key = f"{section}.{_scenario_key(pf)}"
    try:
        spec = parse_sweep({**data, "grid": {key: [value]}})
    except ValueError:
        return False  # a cross-field rule rejects it on this base: fine, checked elsewhere
    vals, _ = run_inputs(spec, [0])
    law, veh = build_scenario(apply_overrides(spec.base, vals[0]), "run 0").build()
    got = getattr(obj_of(law, veh), pf.name)
    want = math.radians(value) if pf.info.scenario_deg else value
    assert got == pytest.approx(want) if isinstance(want, float) else got == want, key
    return True


@pytest.mark.parametrize("name", LAWS.names())
def test_every_law_round_trips_through_a_scenario_file_and_a_sweep_field(tmp_path, name):
    data = _base_for(law=name)
    _roundtrip(tmp_path, data)
    swept = [pf.name for pf in param_fields(LAWS[name]) if pf.info.scenario
             and _sweep_field_reaches_object(data, "guidance", pf, lambda law, veh: law)]
    assert swept, f"no parameter of {name} could be swept"


@pytest.mark.parametrize("name", [n for n in VEHICLES.names() if not VEHICLES[n].external])
def test_every_vehicle_round_trips_through_a_scenario_file_and_a_sweep_field(tmp_path, name):
    data = _base_for(vehicle=name)
    _roundtrip(tmp_path, data)
    swept = [pf.name for pf in param_fields(VEHICLES[name]) if pf.info.scenario
             and _sweep_field_reaches_object(data, "vehicle", pf, lambda law, veh: veh)]
    assert "speed" in swept


@pytest.mark.parametrize("name", CURVES.names())
def test_every_curve_round_trips(tmp_path, name):
    cls = CURVES[name]
    data = _base_for()
    data["curve"] = {"type": name, **{pf.name: 150.0 if pf.name != "n" else 4.0
                                      for pf in param_fields(cls) if pf.info.required},
                     "rotation_deg": 30.0}
    _roundtrip(tmp_path, data)
    law, _ = parse_scenario(data).build()
    assert law.curve.rotation == pytest.approx(math.radians(30.0))


def test_schema_defaults_are_the_dataclass_defaults():
    for reg, section in ((LAWS, "guidance"), (VEHICLES, "vehicle")):
        for name, cls in reg.items():
            if getattr(cls, "external", False):
                continue
            data = _base_for(**({"law": name} if section == "guidance" else {"vehicle": name}))
            law, veh = parse_scenario(data).build()
            obj = law if section == "guidance" else veh
            for f in dataclasses.fields(cls):
                if f.name in ("curve", "direction") or f.default is dataclasses.MISSING:
                    continue
                assert getattr(obj, f.name) == f.default, (name, f.name)


def test_top_level_names_load_on_first_use():
    import subprocess
    import sys

    assert set(glass_guidance.__all__) == set(glass_guidance._EXPORTS)
    for name in glass_guidance.__all__:
        assert getattr(glass_guidance, name) is not None, name
    # importing the package loads none of the heavy libraries (they load where used; numba
    # itself loads a little of scipy)
    heavy = ("pandas", "scipy.interpolate", "matplotlib", "pyarrow", "pydantic")
    code = (f"import sys, glass_guidance; print(sorted(m for m in {heavy!r} "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_a_run_and_its_data_files_load_no_pandas(tmp_path):
    """``simulate``, its metrics by name and ``glass run --no-figure`` (summary, CSV, scenario)
    read arrays; pandas loads only for a DataFrame (``res.metrics``, ``result.timeseries``)."""
    import subprocess
    import sys

    example = Path(__file__).resolve().parents[1] / "examples" / "table3_row2_outside_paper.toml"
    code = f"""
import sys
from glass_guidance import Circle, CourseLoop, Glass, simulate
from glass_guidance.cli import main
res = simulate(Glass(Circle(radius=200.0), k=0.02), CourseLoop(speed=20.0), [[450.0, -250.0]],
               t_final=30.0, record=True)
assert res.metric("status")[0] == "ok" and res.run(0)["e"].size > 0
try:
    main(["run", {str(example)!r}, "--out", {str(tmp_path / "run")!r}, "--no-figure"])
except SystemExit as exc:
    assert not exc.code, exc.code
before = "pandas" in sys.modules
frame = res.metrics
print(before, "pandas" in sys.modules, list(frame.columns[-2:]))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    assert out == "False True ['max_range_m', 'status']"
    assert (tmp_path / "run" / "timeseries.csv").is_file()
