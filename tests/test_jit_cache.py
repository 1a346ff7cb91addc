"""The compile cache: a second process reuses the compiled integrator, an edited kernel never
runs stale (the cache is keyed on the sources compiled code depends on), an edit elsewhere keeps
the compiled code."""

from __future__ import annotations

import ast
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba as nb
import pytest

import glass_guidance

#: how the process came by the law dispatch every loop binds: signatures compiled, loaded
DISPATCH = """
from glass_guidance.laws.base import LAWS
from glass_guidance.laws.dispatch import law_dispatch, law_table
stats = law_dispatch(law_table(LAWS, stateful=True)).stats
dispatch = [sum(stats.cache_misses.values()), sum(stats.cache_hits.values())]
"""

SCRIPT = """
import json
from glass_guidance import Circle, CourseLoop, Glass, simulate
r = simulate(Glass(curve=Circle(radius=200.0), k=0.02), CourseLoop(speed=20.0),
             [450.0, -250.0], t_final=40.0, tube=0.5, record=False)
""" + DISPATCH + """
print(json.dumps({"t": float(r.metrics["tube_entry_time_s"][0]),
                  "rmin": float(r.metrics["min_range_m"][0]), "dispatch": dispatch}))
"""


LEAN = """
import json, sys
from glass_guidance import Circle, CourseLoop, Glass, simulate
from glass_guidance.online import Guidance
law = Glass(curve=Circle(radius=200.0), k=0.02)
r = simulate(law, CourseLoop(speed=20.0), [[450.0, -250.0], [300.0, 10.0]], t_final=30.0)
one = simulate(law, CourseLoop(speed=20.0), [450.0, -250.0], t_final=30.0, record=True)
ts = one.run(0).to_pandas()
sp = Guidance(law, speed=20.0).update(0.0, (450.0, -250.0, 0.0), (-20.0, 0.0, 0.0))
from numba.core.imputils import builtin_registry
from numba.core.registry import cpu_target
installed = builtin_registry in cpu_target.target_context._registries  # what refresh() installs
""" + DISPATCH + """
print(json.dumps({"rmin": r.metrics["min_range_m"].tolist(), "lam": float(ts["lambda"].sum()),
                  "course": sp.course, "registries": installed,
                  "scipy_linalg": "scipy.linalg" in sys.modules, "dispatch": dispatch}))
"""


def _run(pkg_root: Path, cache: Path, script: str = SCRIPT) -> dict:
    # the scalar integrator (the one that calls the edited geometry kernel; the SIMD path has
    # its own lane kernels, cached the same way)
    env = {**os.environ, "PYTHONPATH": str(pkg_root), "GLASS_GUIDANCE_CACHE_DIR": str(cache),
           "GLASS_GUIDANCE_VECTOR": "off"}
    out = subprocess.run([sys.executable, "-c", script], env=env, check=True,
                         capture_output=True, text=True, cwd=pkg_root).stdout
    return json.loads(out.strip().splitlines()[-1])


def _entries(cache: Path) -> dict[str, tuple[int, int]]:
    """Every file of the cache with its modification time and size (a rewrite shows)."""
    return {str(p.relative_to(cache)): (p.stat().st_mtime_ns, p.stat().st_size)
            for p in cache.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_second_process_reuses_and_an_edit_invalidates(tmp_path):
    # one copy of the package, compiled into a fresh cache twice (before and after the edit)
    pkg = tmp_path / "pkg"
    shutil.copytree(Path(glass_guidance.__file__).parent, pkg / "glass_guidance",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    cache = tmp_path / "cache"
    first = _run(pkg, cache)
    # the integrator and the command's loop (the start's course) call the law dispatch with
    # the same argument types: one compile of it serves both
    assert first.pop("dispatch") == [1, 0]
    files = _entries(cache)
    assert any(f.endswith(".nbi") for f in files) and any("integrators" in f for f in files)
    again = _run(pkg, cache)
    assert again.pop("dispatch") == [0, 0], "both loops load, the dispatch inlined in them"
    assert again == first
    assert _entries(cache) == files, "the second process compiled again instead of loading"
    # a later process loads all it uses without Numba's typing and lowering registries (or
    # scipy.linalg): the integrator compiled above, the online update compiled once here,
    # on the dispatch the integrator compiled (loaded: the same argument types again)
    lean_first = _run(pkg, cache, LEAN)
    assert lean_first.pop("dispatch") == [0, 1]
    assert lean_first.pop("registries"), "the first process compiles, with the registries"
    files = _entries(cache)
    lean = _run(pkg, cache, LEAN)
    assert lean.pop("dispatch") == [0, 0]
    assert _entries(cache) == files, "the second process compiled again"
    assert not lean.pop("registries"), "a cached load installed Numba's registries"
    assert not lean.pop("scipy_linalg"), "a cached load imported scipy.linalg"
    lean_first.pop("scipy_linalg")
    assert lean == lean_first
    # edit a leaf kernel that the integrator calls through another one (curve → law → loop):
    # the circle's radius read from its packed parameters becomes 1 % larger
    kernels = pkg / "glass_guidance" / "geometry" / "kernels.py"
    text = kernels.read_text()
    assert text.count("return cp[4], 0.0, 0.0") == 1
    kernels.write_text(text.replace("return cp[4], 0.0, 0.0", "return 1.01 * cp[4], 0.0, 0.0"))
    edited = _run(pkg, cache)
    assert edited.pop("dispatch") == [1, 0], "the edit compiled the dispatch again"
    assert edited["rmin"] != pytest.approx(first["rmin"], abs=0.5)
    assert edited["rmin"] == pytest.approx(first["rmin"] * 1.01, rel=2e-3)



def _copy(tmp_path: Path) -> Path:
    pkg = tmp_path / "glass_guidance"
    shutil.copytree(Path(glass_guidance.__file__).parent, pkg,
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return pkg


def test_the_key_covers_every_source_compiled_code_reads(tmp_path):
    from glass_guidance.core.jit_cache import compiled_sources, source_hash

    pkg = _copy(tmp_path)
    names = {str(p.relative_to(pkg)) for p in compiled_sources(pkg)}
    # kernels, templates, and what they import without compiling anything themselves: the
    # metric and channel layout and the vehicles' command indices
    assert {"geometry/kernels.py", "sim/integrator_template.py", "sim/vector_template.py",
            "sim/layout.py", "vehicles/base.py", "laws/glass.py"} <= names
    assert not {"plots/figures.py", "cli/run.py", "reproduce/table2.py"} & names
    before = source_hash(pkg)
    figures = pkg / "plots" / "figures.py"
    figures.write_text(figures.read_text() + "\n# an edit outside compiled code\n")
    assert source_hash(pkg) == before, "a plotting edit must keep the compiled code"
    layout = pkg / "sim" / "layout.py"  # read by the kernels at compile time, imports no Numba
    layout.write_text(layout.read_text() + "\n# an edit to a layout the kernels read\n")
    assert source_hash(pkg) != before


def test_a_module_newly_imported_by_a_kernel_joins_the_key(tmp_path):
    from glass_guidance.core.jit_cache import compiled_sources, source_hash

    pkg = _copy(tmp_path)
    assert pkg / "plots" / "labels.py" not in compiled_sources(pkg)
    kernels = pkg / "geometry" / "kernels.py"
    kernels.write_text(kernels.read_text() + "\nfrom glass_guidance.plots import labels  # noqa\n")
    assert pkg / "plots" / "labels.py" in compiled_sources(pkg)
    before = source_hash(pkg)
    labels = pkg / "plots" / "labels.py"
    labels.write_text(labels.read_text() + "\n# now read by compiled code\n")
    assert source_hash(pkg) != before


def _age(pkg: Path, seconds: float) -> None:
    """Make every file of ``pkg`` ``seconds`` old (as an installed package's files are)."""
    import time

    t = time.time() - seconds
    for path in pkg.rglob("*.py"):
        os.utime(path, (t, t))


def test_the_remembered_hash_follows_every_edit(tmp_path):
    from glass_guidance.core.jit_cache import RACY_SECONDS, remembered_hash, source_hash, tree_stamp

    pkg, root = _copy(tmp_path), tmp_path / "cache"
    _age(pkg, 10 * RACY_SECONDS)
    stamp, _ = tree_stamp(pkg)
    first = remembered_hash(pkg, root)
    assert first == source_hash(pkg)
    memo = root / "source-stamps" / stamp
    assert memo.read_text() == first, "an old tree's hash is remembered"
    # the remembered hash is what a later process uses (a marker value shows it is read)
    memo.write_text("0" * 16)
    assert remembered_hash(pkg, root) == "0" * 16
    memo.write_text("not a hash")  # a damaged record is computed again
    assert remembered_hash(pkg, root) == first
    # an edit of a kernel that keeps its size: the stamp changes, the hash is computed afresh
    kernels = pkg / "geometry" / "kernels.py"
    text = kernels.read_text()
    kernels.write_text(text.replace("return cp[4], 0.0, 0.0", "return cp[4], 1.0, 0.0"))
    assert len(kernels.read_text()) == len(text)
    assert tree_stamp(pkg)[0] != stamp
    edited = remembered_hash(pkg, root)
    assert edited == source_hash(pkg) != first
    # just modified: not remembered yet (a second edit in the same tick of a coarse file clock
    # could keep the stamp)
    assert not (root / "source-stamps" / tree_stamp(pkg)[0]).exists()
    # another location with the same files and times is another tree
    other = tmp_path / "other" / "glass_guidance"
    shutil.copytree(pkg, other, copy_function=shutil.copy2)
    assert tree_stamp(other)[0] != tree_stamp(pkg)[0]
    new = other / "sim" / "new_module.py"
    new.write_text("X = 1\n")
    stamp_other = tree_stamp(other)[0]
    new.unlink()
    assert tree_stamp(other)[0] != stamp_other, "adding or removing a file changes the stamp"
    assert remembered_hash(pkg, None) == edited  # no cache root: computed


ONLINE = """
import json
from glass_guidance import Circle, Glass
from glass_guidance.online import Guidance
g = Guidance(Glass(curve=Circle(radius=200.0), k=0.02), speed=20.0)
sp = g.update(0.0, (450.0, -250.0, 0.0), (-20.0, 0.0, 0.0))
print(json.dumps({"course": sp.course, "rate": sp.course_rate}))
"""


def _script(code: str, cache: Path | None = None) -> dict:
    """Run ``code`` in a new process (``cache`` its compile cache, if given); the JSON of its
    last line."""
    env = dict(os.environ) if cache is None else {**os.environ,
                                                  "GLASS_GUIDANCE_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_loads_the_online_update(tmp_path):
    cache = tmp_path / "cache"
    first = _script(ONLINE, cache)
    files = _entries(cache)
    assert any("update_template" in f and f.endswith(".nbi") for f in files), sorted(files)
    assert _script(ONLINE, cache) == first
    assert _entries(cache) == files, "the second process compiled the update again"




@nb.njit
def _local_law(lp, cp, x, y, chi, speed, ideal):  # pragma: no cover - compiled
    # a kernel of a module outside the package (this test module): importable by name, but
    # not covered by the cache's key
    return math.atan2(y, x) + 0.5 * math.pi, 0.0


def test_only_package_kernels_are_cached_on_disk():
    from glass_guidance.core.specialise import cacheable
    from glass_guidance.laws.glass import glass_kernel

    assert cacheable(glass_kernel)
    assert not cacheable(_local_law), "an edit to this module would not change the cache key"


def test_the_online_update_of_a_kernel_outside_the_package_runs_in_memory():
    from glass_guidance.online.step import update_kernel

    update, index = update_kernel(_local_law, False)
    assert index == 0
    from numba.core.caching import NullCache

    assert "glass_guidance_local" in update.py_func.__module__
    assert isinstance(update._cache, NullCache)  # compiled in this process, never written


def test_the_import_scan_sees_what_the_python_parser_sees():
    """The key's import scan (regular expressions) against :mod:`ast` on every package file:
    every package module the parser sees imported, and every file it sees importing Numba, is
    seen by the scan (which may see more: an import in a docstring's example keeps a module in
    the key, which only costs a recompile)."""
    from glass_guidance.core import jit_cache

    pkg = jit_cache.PACKAGE_DIR
    for path in pkg.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text)
        want: set[Path] = set()
        numba_here = False
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert node.level == 0, f"{path}: relative import (the scan reads absolute ones)"
                mod = node.module or ""
                numba_here |= mod.split(".")[0] == "numba"
                if mod.split(".")[0] == "glass_guidance":
                    for name in [mod] + [f"{mod}.{a.name}" for a in node.names]:
                        f = jit_cache._module_file(pkg, name)
                        if f is not None:
                            want.add(f)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    numba_here |= a.name.split(".")[0] == "numba"
                    if a.name.startswith("glass_guidance."):
                        f = jit_cache._module_file(pkg, a.name)
                        if f is not None:
                            want.add(f)
        assert want <= jit_cache._imports(pkg, text), path
        assert bool(jit_cache._NUMBA.search(text)) or not numba_here, path


THREADS = """
import json, threading
from glass_guidance import Circle, CourseLoop, Glass, simulate
law, veh = Glass(curve=Circle(radius=200.0), k=0.02), CourseLoop(speed=20.0)
out, errors = [], []
def first_call():
    try:
        out.append(float(simulate(law, veh, [450.0, -250.0], t_final=20.0)
                         .metrics["min_range_m"][0]))
    except Exception as exc:
        errors.append(repr(exc))
threads = [threading.Thread(target=first_call) for _ in range(4)]
[t.start() for t in threads]
[t.join() for t in threads]
print(json.dumps({"out": out, "errors": errors}))
"""


def test_threads_making_a_processs_first_calls_at_once_all_get_results():
    # the specialised modules are shared: a thread must not see one before it has run
    for _ in range(2):
        got = _script(THREADS)
        assert got["errors"] == [] and len(got["out"]) == 4 and len(set(got["out"])) == 1


def test_a_tree_modified_within_the_racy_window_is_not_remembered(tmp_path, monkeypatch):
    from glass_guidance.core import jit_cache

    pkg, root = _copy(tmp_path), tmp_path / "cache"
    _age(pkg, 0.9 * jit_cache.RACY_SECONDS)
    real = jit_cache.source_hash

    def slow_hash(package_dir):  # hashing that outlasts the window
        import time

        time.sleep(0.2 * jit_cache.RACY_SECONDS)
        return real(package_dir)

    monkeypatch.setattr(jit_cache, "source_hash", slow_hash)
    assert jit_cache.remembered_hash(pkg, root) == real(pkg)
    assert not (root / "source-stamps").exists() or not any((root / "source-stamps").iterdir())
    # a tree changed while it was hashed is not remembered either
    _age(pkg, 10 * jit_cache.RACY_SECONDS)
    layout = pkg / "sim" / "layout.py"

    def editing_hash(package_dir):
        digest = real(package_dir)
        layout.write_text(layout.read_text() + "\n# saved again while hashed\n")
        return digest

    monkeypatch.setattr(jit_cache, "source_hash", editing_hash)
    jit_cache.remembered_hash(pkg, root)
    assert not (root / "source-stamps").exists() or not any((root / "source-stamps").iterdir())
    # a dangling link (an editor's lock file) is neither read nor stamped
    (pkg / "geometry" / ".#kernels.py").symlink_to(tmp_path / "nowhere")
    monkeypatch.setattr(jit_cache, "source_hash", real)
    assert jit_cache.remembered_hash(pkg, None) == real(pkg)
