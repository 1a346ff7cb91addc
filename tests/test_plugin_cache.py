"""A plug-in's kernels in the compile cache: keyed on its module's source and every local
module it imports, loaded by a second process, compiled afresh after an edit anywhere along
its imports; kept in memory when they cannot be keyed."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numba as nb
import pytest

from glass_guidance.core import plugin_sources
from glass_guidance.core.specialise import bound_source, cacheable
from glass_guidance.laws import dispatch

# a three-module chain: the law's kernel calls a helper, which calls a leaf of a third module
LEAF = """
import numba as nb


@nb.njit(cache=True)
def value():
    return 1.0
"""
HELPER = """
import numba as nb

from plug_leaf import value


@nb.njit(cache=True)
def scale(lookahead):
    return lookahead * value()
"""
LAW = """
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np

from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import polar_rates
from glass_guidance.laws import GuidanceLaw
from plug_helper import scale


@nb.njit(cache={cache})
def pursuit_kernel(lp, cp, x, y, chi, speed, ideal):
    lookahead, s = scale(lp[0]), lp[1]
    px, py = x - cp[1], y - cp[2]
    d = math.hypot(px, py)
    g = math.atan2(py, px)
    r_minus_d = cp[4] - d
    chi_d = g + math.atan2(s * lookahead, r_minus_d)
    if ideal:
        chi = chi_d
    ddot, gdot = polar_rates(chi, g, d, speed)
    return wrap_angle(chi_d), gdot + s * lookahead * ddot / (r_minus_d**2 + lookahead**2)


@dataclass(frozen=True)
class Pursuit(GuidanceLaw):
    lookahead: float = param(80.0, unit="m", gt=0, doc="look-ahead")
    name: ClassVar[str] = "plug-pursuit"
    kernel: ClassVar[Any] = pursuit_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("L", "s")
    circle_only: ClassVar[bool] = True

    def params(self):
        return np.array([float(self.lookahead), float(self.direction)])
"""
# the helpers imported before the package, so Numba's own locator first placed their caches
SCRIPT = """
import json
import plug_helper  # noqa: F401
from numba.core import event

compiles = []
class Count(event.Listener):
    def on_start(self, ev): pass
    def on_end(self, ev): compiles.append(ev.data["dispatcher"].py_func.__qualname__)
event.register("numba:compile", Count())

import numpy as np
from glass_guidance import Circle, Kinematic, simulate
from plug_law import Pursuit, pursuit_kernel
# the kernel called from Python first (as check_law and the tutorials do): it loads from the
# cache itself, which must not keep its loops from the cache
pursuit_kernel(np.array([80.0, 1.0]), Circle(radius=200.0).params(), 450.0, -250.0, 0.0, 20.0,
               False)
r = simulate(Pursuit(curve=Circle(radius=200.0)), Kinematic(speed=20.0), [450.0, -250.0],
             t_final=90.0, tube=0.5)
print(json.dumps({"t": float(r.metric("tube_entry_time_s")[0]), "compiles": compiles}))
"""


def _plugin(tmp_path: Path, cache: bool = True) -> Path:
    for name, text in (("plug_leaf", LEAF), ("plug_helper", HELPER),
                       ("plug_law", LAW.replace("{cache}", str(cache)))):
        _write(tmp_path / f"{name}.py", textwrap.dedent(text))
    return tmp_path


def _write(path: Path, text: str) -> None:
    """Write ``path`` as a file saved before this process started (a source modified since
    gives no key: the code in memory may predate the edit)."""
    path.write_text(text)
    old = time.time() - 3600.0
    os.utime(path, (old, old))


def _run(folder: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(folder), "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, cwd=folder, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_loads_a_plugin_and_an_edit_along_its_imports_compiles(tmp_path):
    folder = _plugin(tmp_path)
    first = _run(folder)
    assert "run_batch" in first["compiles"] and "pursuit_kernel" in first["compiles"]
    assert 10.0 < first["t"] < 60.0
    again = _run(folder)
    assert again == {"t": first["t"], "compiles": []}, "the second process compiled again"
    # the helpers' own caches sit with the plug-in's key, not in Numba's __pycache__ (which
    # checks a function against its own file only)
    assert not list(folder.rglob("*.nbi"))
    # the leaf, two imports away from the law, returns 2: the look-ahead doubles
    leaf = folder / "plug_leaf.py"
    leaf.write_text(leaf.read_text().replace("return 1.0", "return 2.0"))
    edited = _run(folder)
    assert "run_batch" in edited["compiles"] and "value" in edited["compiles"]
    assert edited["t"] > first["t"] + 1.0, "the edited leaf did not reach the cached loop"


@pytest.fixture(autouse=True)
def _forget():
    """The plug-in modules and their keys are this test's alone."""
    yield
    for name in [n for n in sys.modules if n.startswith("plug_")]:
        del sys.modules[name]
    plugin_sources._KEYS.clear()


def _import(folder: Path, name: str):
    sys.path.insert(0, str(folder))
    try:
        __import__(name)
        return sys.modules[name]
    finally:
        sys.path.remove(str(folder))


def test_the_key_covers_the_local_imports_and_follows_their_edits(tmp_path):
    folder = _plugin(tmp_path)
    law = _import(folder, "plug_law")
    key = plugin_sources.plugin_key("plug_law")
    assert key is not None
    # the package, numpy, Numba and the standard library are keyed elsewhere
    assert set(plugin_sources.plugin_modules("plug_law")) == {"plug_law", "plug_helper",
                                                              "plug_leaf"}
    assert cacheable(law.pursuit_kernel)
    template = Path(dispatch.__file__).with_name("dispatch_template.py")
    text = bound_source(template, {"K": law.pursuit_kernel}, "", True)
    assert f"from plug_law import pursuit_kernel as K\n# the sources of plug_law: {key}" in text
    # an edit two imports away: the sources give another key (another process would use it),
    # and this process, whose code may predate the edit, none
    leaf = folder / "plug_leaf.py"
    _write(leaf, leaf.read_text() + "\n# an edit two imports away\n")
    assert plugin_sources._walk("plug_law")[0] not in (None, key), "the key kept its value"
    assert plugin_sources.plugin_key("plug_law") is None
    leaf.write_text(leaf.read_text())  # saved now, after this process started
    plugin_sources._KEYS.clear()
    assert plugin_sources.plugin_key("plug_law") is None
    # an installed distribution is keyed on its version and records; a relative import a
    # module cannot resolve, or a top-level module not found, gives no key
    _write(folder / "plug_installed.py", "import pytest\n")
    _write(folder / "plug_relative.py", "from . import nowhere\n")
    _write(folder / "plug_missing.py", "import plug_not_there_yet\n")
    _import(folder, "plug_installed")
    installed = plugin_sources.plugin_key("plug_installed")
    assert installed is not None
    from importlib.metadata import version

    assert plugin_sources._version("pytest").startswith(f"pytest=={version('pytest')} ")
    sys.path.insert(0, str(folder))
    try:
        assert plugin_sources.module_file("plug_relative") == folder / "plug_relative.py"
        assert plugin_sources.plugin_key("plug_relative") is None
        assert plugin_sources.plugin_key("plug_missing") is None
        # a local module named as one of the standard library's (not imported: what would
        # run is the local file) is read like any other
        shadow = next(n for n in ("wave", "sndhdr", "mailcap", "nntplib", "cgitb")
                      if n not in sys.modules)
        _write(folder / "plug_shadow.py", f"import {shadow}\n")
        _write(folder / f"{shadow}.py", "X = 1\n")
        assert shadow in plugin_sources._walk("plug_shadow")[1]
    finally:
        sys.path.remove(str(folder))


def test_kernels_that_cannot_be_keyed_stay_in_memory(tmp_path):
    law = _import(_plugin(tmp_path, cache=False), "plug_law")
    assert not cacheable(law.pursuit_kernel), "a kernel without cache=True was cached"

    def closure():
        @nb.njit(cache=True)
        def inner(x):
            return x

        return inner

    assert not cacheable(closure())


def test_a_later_import_joins_the_key_and_a_reload_never_reuses_old_bindings(tmp_path,
                                                                             monkeypatch):
    from glass_guidance.core.specialise import specialise

    folder = _plugin(tmp_path)
    monkeypatch.syspath_prepend(str(folder))
    _write(folder / "plug_late.py", "X = 1\n")
    law = folder / "plug_law.py"
    _write(law, law.read_text() + "\n\ndef late():\n    import plug_late  # noqa: F401\n")
    mod = _import(folder, "plug_law")
    assert "plug_late" not in sys.modules
    assert cacheable(mod.pursuit_kernel)  # a module not imported yet is read, not imported
    assert "plug_late" in plugin_sources.plugin_modules("plug_law")
    assert "plug_late" not in sys.modules
    # a kernel reloaded unchanged is another object: the module bound to the old one is not
    # reused for it
    template = tmp_path / "plug_template.py"
    _write(template, "# >>> bindings\nK = None\nCACHE = False\n# <<< bindings\n")
    first = specialise(template, {"K": mod.pursuit_kernel})
    assert first["K"] is mod.pursuit_kernel and "specialised" in first["__name__"]
    importlib.reload(mod)
    again = specialise(template, {"K": mod.pursuit_kernel})
    assert again["K"] is mod.pursuit_kernel and "local" in again["__name__"]
    key = plugin_sources.plugin_key("plug_law")
    _write(folder / "plug_late.py", "X = 22\n")
    assert plugin_sources._walk("plug_law")[0] not in (None, key)


def test_local_functions_are_placed_with_their_key_as_they_are_decorated(tmp_path):
    from numba.core.caching import FunctionCache

    from glass_guidance.core import jit_cache

    folder = _plugin(tmp_path)
    mod = _import(folder, "plug_law")
    # decorated after the package's import: placed at once, each with its own module's key
    # (those decorated before it are placed when a plug-in needs them: the slow test above)
    for fn in (sys.modules["plug_helper"].scale, mod.pursuit_kernel,
               sys.modules["plug_leaf"].value):
        locator = fn._cache._impl.locator
        assert isinstance(locator, jit_cache.PackageCacheLocator) and locator.is_plugin
        name = fn.py_func.__module__
        assert locator.get_cache_path().endswith(
            f"_plugins/{name}-{plugin_sources.plugin_key(name)}")
        # loaded by Numba's own cache class, not the package's lean one
        assert type(fn._cache) is FunctionCache
    assert cacheable(mod.pursuit_kernel)
    # a function of an installed library's file keeps Numba's own locators
    assert jit_cache.PackageCacheLocator.from_function(_plugin, nb.__file__) is None


@pytest.mark.slow
def test_a_helper_loaded_from_numbas_own_cache_keeps_the_plugin_out_of_it(tmp_path):
    folder = _plugin(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(folder)}
    warm = "import plug_leaf; plug_leaf.value()"  # without the package: Numba's __pycache__
    subprocess.run([sys.executable, "-c", warm], env=env, check=True, cwd=folder)
    assert list(folder.rglob("plug_leaf.value-*.nbi"))
    check = (warm + "; assert sum(plug_leaf.value.stats.cache_hits.values()) == 1\n"
             "from glass_guidance.core.jit_cache import PackageCacheLocator\n"
             "from glass_guidance.core.specialise import cacheable\n"
             "import plug_law\n"
             "assert not cacheable(plug_law.pursuit_kernel), 'cached over Numba-cache code'\n"
             "loc = plug_law.pursuit_kernel._cache._impl.locator\n"
             "assert not isinstance(loc, PackageCacheLocator), 'the kernel placed with its key'\n")
    subprocess.run([sys.executable, "-c", check], env=env, check=True, cwd=folder)


def test_a_scripts_kernel_is_importable_from_main(tmp_path, monkeypatch):
    import importlib.util

    from glass_guidance.core.specialise import importable_name

    folder = _plugin(tmp_path)
    script = folder / "plug_script.py"
    _write(script, LAW.replace("{cache}", "True"))
    monkeypatch.syspath_prepend(str(folder))
    spec = importlib.util.spec_from_file_location("__main__", script)
    main = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "__main__", main)
    spec.loader.exec_module(main)
    assert importable_name(main.pursuit_kernel) == ("__main__", "pursuit_kernel")
    assert cacheable(main.pursuit_kernel)
    assert plugin_sources.module_file("__main__") == script.resolve()
    monkeypatch.setattr(main, "__file__", None)  # a notebook's: no source to key
    plugin_sources._KEYS.clear()
    assert importable_name(main.pursuit_kernel) is None and not cacheable(main.pursuit_kernel)


def test_a_module_attribute_that_raises_does_not_stop_a_decoration(tmp_path):
    _write(tmp_path / "plug_proxy.py", textwrap.dedent("""
        import numba as nb


        class Proxy:
            def __getattr__(self, name):
                raise RuntimeError("a lazy proxy")


        proxy = Proxy()


        @nb.njit(cache=True)
        def after(x):
            return x + 1.0
        """))
    mod = _import(tmp_path, "plug_proxy")
    assert mod.after(1.0) == 2.0
    assert plugin_sources.plugin_key("plug_proxy") is not None


def test_another_module_under_the_same_name_gets_its_own_key(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    for folder, value in ((first, "1.0"), (second, "2.0")):
        folder.mkdir()
        _write(folder / "plug_same.py", f"import numba as nb\n\n\n@nb.njit(cache=True)\n"
                                        f"def value():\n    return {value}\n")
    one = _import(first, "plug_same")
    key = plugin_sources.plugin_key("plug_same")
    del sys.modules["plug_same"]  # as a second `%run`, or runpy, would replace it
    two = _import(second, "plug_same")
    assert one is not two and plugin_sources.plugin_key("plug_same") not in (None, key)
    assert two.value() == 2.0
