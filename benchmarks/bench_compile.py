"""Benchmark: what a cold machine pays to compile each integrator (prints its figures).

Each round starts a fresh Python process on an empty compile cache (its own temporary
``GLASS_GUIDANCE_CACHE_DIR``) that evaluates GLASS once and then flies it, one vehicle after
the other, and times the first call of each step in process CPU time (compiling is
single-threaded, so CPU time is what it costs, and it leaves out time the process waited for a
core):

1. the law dispatch: the first ``Glass.command`` call of the process (the branch on the law's
   index over every built-in law, and the command's loop), timed on its own;
2. the kinematic vehicle: the first integrator of the process, with the step parts every
   vehicle shares (the law dispatch now loaded);
3. the course loop (its own parts only);
4. the OS4 in paper mode (its controller and plant);
5. a course-loop batch about a circle on the vector path (``GLASS_GUIDANCE_VECTOR=on``: the
   SIMD integrator of GLASS × course loop × circle).

Before the law dispatch was timed on its own (step 1), step 2 included it.

It also prints the import time and whether the tube-entry times are the same in every round.

Usage: ``python benchmarks/bench_compile.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, os, time
t = time.process_time()
import numpy as np
from glass_guidance import Circle, CourseLoop, Glass, Kinematic, simulate
from glass_guidance.vehicles.os4 import OS4
out = {"import": time.process_time() - t}
law = Glass(Circle(radius=200.0), k=0.02)
t = time.process_time()
law.command(450.0, -250.0)
out["law dispatch"] = time.process_time() - t
flights = [
    ("kinematic", law, Kinematic(speed=20.0), [[450.0, -250.0]], {}),
    ("course loop", law, CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5), [[450.0, -250.0]],
     {}),
    ("OS4 (paper)", Glass(Circle(radius=20.0), k=0.08), OS4(mode="paper"), [(40.0, 0.0, 2.0)],
     {"dt": 0.05}),
]
entry = {}
for name, lw, veh, starts, kw in flights:
    t = time.process_time()
    res = simulate(lw, veh, starts, t_final=40.0, tube=0.5, record=False, **kw)
    out[name] = time.process_time() - t
    entry[name] = float(res.metric("tube_entry_time_s")[0])
os.environ["GLASS_GUIDANCE_VECTOR"] = "on"
rng = np.random.default_rng(1)
pos = np.column_stack([rng.uniform(250.0, 600.0, 64), rng.uniform(-600.0, 600.0, 64)])
t = time.process_time()
res = simulate(law, CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5), pos, t_final=20.0,
               tube=0.5, record=False)
out["vector course loop"] = time.process_time() - t
out["vector path ran"] = res.info.extra.get("path") == "vector"
out["entry"] = entry
print(json.dumps(out))
"""

STEPS = ("import", "law dispatch", "kinematic", "course loop", "OS4 (paper)", "vector course loop")


def one_round() -> dict:
    """One fresh process on an empty compile cache; its figures as a dict."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "GLASS_GUIDANCE_CACHE_DIR": cache}
        env.pop("GLASS_GUIDANCE_VECTOR", None)
        # stderr passes through, so a failing child's traceback is shown
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, check=True,
                             stdout=subprocess.PIPE, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds (fresh processes)")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be at least 1, got {args.repeat}")
    rounds = []
    for k in range(args.repeat):
        r = one_round()
        rounds.append(r)
        figures = ", ".join(f"{s} {r[s]:.2f} s" for s in STEPS)
        print(f"round {k + 1}: {figures} (CPU time; vector path ran: {r['vector path ran']})")
    entries = {json.dumps(r["entry"], sort_keys=True) for r in rounds}
    print(f"tube-entry times the same in every round: {len(entries) == 1} "
          f"({', '.join(f'{n} {t:.6f} s' for n, t in rounds[0]['entry'].items())})")
    for s in STEPS:
        vals = [r[s] for r in rounds]
        print(f"  {s}: {min(vals):.2f}-{max(vals):.2f} s over {len(vals)} rounds")


if __name__ == "__main__":
    main()
