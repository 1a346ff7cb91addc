"""Start-up benchmark: what a new process pays before its first result (prints its figures).

Each figure is measured in fresh processes, as a user meets it:

1. ``import glass_guidance`` (wall time inside the process, ``--repeat`` processes);
2. the first ``simulate`` result of a process, GLASS on the course loop (one 60 s run), after
   its imports: the first process of the compile cache (``--cold``: a fresh, empty cache, so
   it compiles) and then ``--repeat`` further processes, which load the integrator from the
   cache; each prints the import and first-result times, what the metrics as a DataFrame
   (``res.metrics``, pandas' import) cost on top, and whether Numba's typing and lowering
   registries were loaded (a cached load needs none);
3. ``glass run examples/table3_row2_outside_paper.toml --out DIR`` end to end (the command's
   wall time, ``--repeat`` times after a first run), with the figure and with ``--no-figure``;
4. a plug-in law, the custom-law tutorial's (``docs/tutorials/custom_law.py`` imported as a
   module, its kernel compiled with ``cache=True``), on the course loop: the first result of
   a first process (it compiles, unless the cache holds this version of the tutorial) and of
   ``--repeat`` later ones, which load the loops keyed on the tutorial's source;
5. with ``--cold``, every built-in law on the course loop, one after the other in one process
   on another fresh cache: each law's first result (the first compiles the vehicle's
   integrator, which serves every built-in law).

Targets (issue 13): import <= 0.6 s; a second process's first result <= 0.5 s; ``glass run``
<= 1.5 s on its second invocation.

The package is byte-compiled first (``compileall``, as ``pip install .`` does): in a
development checkout under ``PYTHONDONTWRITEBYTECODE=1`` every process would otherwise compile
the package's modules from source again (0.06 s of ``glass run``), which no installed copy
does. The line ``bytecode`` says what was found.

Usage::

    python benchmarks/bench_start.py [--repeat 5] [--cold]
"""

from __future__ import annotations

import argparse
import compileall
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "table3_row2_outside_paper.toml"

_FIRST = r"""
import json, sys, time
t0 = time.perf_counter()
import glass_guidance
from glass_guidance import Circle, CourseLoop, Glass, simulate
t1 = time.perf_counter()
law = Glass(Circle(radius=200.0), k=0.02)
veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
res = simulate(law, veh, [[450.0, -250.0]], t_final=60.0)
t2 = time.perf_counter()
assert str(res.metric("status")[0]) == "ok"
pandas_before = "pandas" in sys.modules
table = res.metrics  # the metrics as a DataFrame: pandas' import
t3 = time.perf_counter()
assert str(table["status"].iloc[0]) == "ok"
from numba.core.imputils import builtin_registry
from numba.core.registry import cpu_target
print(json.dumps({"import": t1 - t0, "first_result": t2 - t1, "frame": t3 - t2,
                  "pandas_before": pandas_before,
                  "registries": builtin_registry in cpu_target.target_context._registries}))
"""

_LAWS = r"""
import json, time
from glass_guidance import Circle, CourseLoop, simulate
from glass_guidance.laws.registry import LAW_INFO, make_law
veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
times = {}
for name in LAW_INFO:
    t = time.perf_counter()
    res = simulate(make_law(name, Circle(radius=200.0)), veh, [[450.0, -250.0]], t_final=60.0)
    times[name] = time.perf_counter() - t
print(json.dumps(times))
"""

_PLUGIN = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
t0 = time.perf_counter()
from glass_guidance import Circle, CourseLoop, simulate
from custom_law import TangentPursuit
t1 = time.perf_counter()
law = TangentPursuit(curve=Circle(radius=200.0), lookahead=80.0)
res = simulate(law, CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5), [[450.0, -250.0]],
               t_final=60.0)
t2 = time.perf_counter()
assert str(res.metric("status")[0]) == "ok"
print(json.dumps({"import": t1 - t0, "first_result": t2 - t1}))
"""

_IMPORT = "import time; t = time.perf_counter(); import glass_guidance; " \
          "print(time.perf_counter() - t)"


def _python(code: str, env: dict[str, str], *args: str) -> str:
    return subprocess.run([sys.executable, "-c", code, *args], env=env, check=True,
                          capture_output=True, text=True).stdout


def _glass_run(out: Path, env: dict[str, str], figure: bool) -> float:
    glass = Path(sys.executable).with_name("glass")  # the console script beside this Python
    cmd = [str(glass) if glass.exists() else "glass", "run", str(SCENARIO), "--out", str(out)]
    if not figure:
        cmd.append("--no-figure")
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    return time.perf_counter() - t


def _calibration() -> float:
    """Seconds for a fixed pure-Python loop (10^7 additions, best of 3): the machine's speed
    at the time, to compare runs on a shared machine whose speed drifts with its neighbours'
    load (start-up is interpreter-bound)."""
    best = math.inf
    for _ in range(3):
        t, s = time.perf_counter(), 0
        for i in range(10_000_000):
            s += i
        best = min(best, time.perf_counter() - t)
    return best


def _span(xs: list[float]) -> str:
    xs = sorted(xs)
    return f"median {xs[len(xs) // 2]:.2f} s (range {xs[0]:.2f}-{xs[-1]:.2f} s, {len(xs)} runs)"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="processes per figure")
    ap.add_argument("--cold", action="store_true",
                    help="start from an empty compile cache (the first process compiles)")
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error("--repeat must be at least 1")
    env = dict(os.environ)
    tmp = tempfile.TemporaryDirectory()
    if a.cold:
        env["GLASS_GUIDANCE_CACHE_DIR"] = str(Path(tmp.name) / "cache")
    print(f"python {sys.version.split()[0]}, cores {os.cpu_count()}, "
          f"compile cache {'fresh' if a.cold else 'as configured'}, load average "
          f"{os.getloadavg()[0]:.2f}, calibration loop {_calibration():.3f} s (10^7 Python "
          "additions; a slower machine state reads higher)")

    import glass_guidance

    package = Path(glass_guidance.__file__).parent
    had = sum(1 for _ in package.rglob("__pycache__/*.pyc"))
    compileall.compile_dir(str(package), quiet=1)
    print(f"bytecode: {had} .pyc files found in {package.name}, the package then compiled "
          "(compileall, as pip install does)")

    imports = [float(_python(_IMPORT, env)) for _ in range(a.repeat)]
    print(f"import glass_guidance: {_span(imports)} (target <= 0.6 s)")

    t = time.perf_counter()
    first = json.loads(_python(_FIRST, env))
    print(f"first process: first result {first['first_result']:.2f} s after its imports "
          f"(whole process {time.perf_counter() - t:.2f} s)")
    later = [json.loads(_python(_FIRST, env)) for _ in range(a.repeat)]
    print(f"later processes: first result {_span([r['first_result'] for r in later])} after "
          f"imports of {_span([r['import'] for r in later])} (target <= 0.5 s)")
    print(f"  then the metrics as a DataFrame (res.metrics: pandas' import) "
          f"{_span([r['frame'] for r in later])}; pandas imported before it in "
          f"{sum(r['pandas_before'] for r in later)} of {len(later)}")
    loaded = sum(r["registries"] for r in later)
    print(f"  Numba's typing and lowering registries loaded in {loaded} of {len(later)} later "
          "processes (a cached load needs none)")

    out = Path(tmp.name) / "run"
    t0 = _glass_run(out, env, True)
    with_fig = [_glass_run(out, env, True) for _ in range(a.repeat)]
    no_fig = [_glass_run(out, env, False) for _ in range(a.repeat)]
    print(f"glass run {SCENARIO.name}: first {t0:.2f} s; then with the figure {_span(with_fig)}, "
          f"with --no-figure {_span(no_fig)} (target <= 1.5 s)")
    tutorials = str(ROOT / "docs" / "tutorials")
    t = time.perf_counter()
    first = json.loads(_python(_PLUGIN, env, tutorials))
    print(f"plug-in law (docs/tutorials/custom_law.py): first process's first result "
          f"{first['first_result']:.2f} s (whole process {time.perf_counter() - t:.2f} s)")
    later = [json.loads(_python(_PLUGIN, env, tutorials)) for _ in range(a.repeat)]
    print(f"  later processes: first result {_span([r['first_result'] for r in later])} after "
          f"imports of {_span([r['import'] for r in later])} (target <= 0.5 s)")
    if a.cold:
        env["GLASS_GUIDANCE_CACHE_DIR"] = str(Path(tmp.name) / "cache-laws")
        laws = json.loads(_python(_LAWS, env))
        print("every built-in law on the course loop, first results in one process on a fresh "
              "cache: " + ", ".join(f"{k} {v:.2f} s" for k, v in laws.items())
              + f" (total {sum(laws.values()):.2f} s)")
    tmp.cleanup()


if __name__ == "__main__":
    main()
