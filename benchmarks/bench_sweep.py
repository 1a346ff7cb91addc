"""Sweep throughput benchmark (prints its figures; not a timed test).

10,000 course-loop runs (V = 20 m/s, r_d = 200 m, k_G = 0.02, k_chi = 50 1/s,
omega_max = 0.5 rad/s, no feed-forward, 60 s, starts 20-600 m from the centre uniform in area,
headings uniform, tube 0.5 m), seeded through the sweep engine:

1. compile / warm-up time (excluded from the rest, reported separately);
2. wall time of the 10,000 runs: the compiled kernel alone (``simulate_packed``) and the whole
   sweep runner (expansion + seeding + packing + kernel + table, ``compute_runs``);
   and, on one thread over 2,000 of them, the kernel's cost per Runge–Kutta stage;
3. accuracy of the tube-entry time against a fine-step reference (dt / ``--ref-factor``) over
   ``--ref-runs`` of the same runs (percentiles of |ΔT|, fraction within 1 ms), with a check
   that the reference itself has converged (dt/f vs dt/2f);
4. the ratio against a plain ``scipy.integrate.solve_ivp`` loop (RK45, pure-Python right-hand
   side, tube event, same 60 s horizon) over ``--ivp-runs`` of the same runs, measured here, at
   each tolerance of ``--ivp-rtol`` (default 1e-5 ... 1e-8) with that loop's own accuracy
   against the same reference, so the ratio can be read at matched accuracy;
5. the peak memory of ``simulate`` (the user-facing call, default options: no recording for a
   batch) on the 10,000 course-loop runs: the peak of the allocations it makes (tracemalloc,
   which sees NumPy's arrays) and the process's peak resident memory after it (target < 500 MB);
6. optionally (``--memory N``), a streamed N-run sweep through ``run_sweep`` into a temporary
   directory with its peak resident memory (run it alone: ``--memory 1000000 --only-memory``).

Items 2-4 are measured for both batch paths in the same run: the vector path (runs in SIMD
blocks, :mod:`glass_guidance.sim.vector`; what ``simulate_packed`` takes for this problem) and
the scalar path (``GLASS_GUIDANCE_VECTOR=off``); each line names the path that ran
(``SimResult.info.extra["path"]``). The fine-step reference is always the scalar path's.

Usage::

    python benchmarks/bench_sweep.py [--dt 0.05] [--ref-runs 10000] [--ivp-runs 40]
    python benchmarks/bench_sweep.py --only-memory --memory 1000000 --memory-t-final 2
"""

from __future__ import annotations

import argparse
import math
import resource
import tempfile
import time

import numpy as np

from glass_guidance.sweep import compute_runs, parse_sweep, run_sweep
from glass_guidance.sweep.expand import run_inputs

V, R_D, K_G, K_CHI, W_MAX, T_F, TUBE = 20.0, 200.0, 0.02, 50.0, 0.5, 60.0, 0.5


def make_spec(n: int, dt: float, t_final: float = T_F, seed: int = 2026):
    """The benchmark's sweep (inline base scenario + Monte Carlo over start and heading)."""
    return parse_sweep({
        "name": "bench",
        "curve": {"type": "circle", "radius": R_D},
        "guidance": {"law": "glass", "k": K_G},
        "vehicle": {"model": "course-loop", "speed": V, "k_chi": K_CHI, "omega_max": W_MAX},
        "initial": {"position": [450.0, -250.0]},
        "run": {"t_final": t_final, "tube": TUBE, "dt": dt},
        "monte_carlo": {"n": n, "seed": seed,
                        "initial.position": {"dist": "annulus", "r_min": 20.0, "r_max": 600.0},
                        "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0}},
    }, "bench")


def packed_inputs(spec, idx):
    """Packed rows for ``simulate_packed`` (what the runner builds), for the kernel-only time."""
    from glass_guidance.geometry import Circle
    from glass_guidance.laws import Glass
    from glass_guidance.sim.simulate import initial_states
    from glass_guidance.vehicles import CourseLoop

    law = Glass(Circle(radius=R_D), k=K_G)
    veh = CourseLoop(speed=V, k_chi=K_CHI, omega_max=W_MAX)
    vals, _ = run_inputs(spec, idx)
    pos = np.array([v["initial.position"] for v in vals])
    crs = np.radians([v["initial.course_deg"] for v in vals])
    return law, veh, initial_states(law, veh, pos, crs), pos, crs


PATHS = ("vector", "scalar")


def use_path(path: str) -> None:
    """Select the batch path for the following calls (``GLASS_GUIDANCE_VECTOR``)."""
    import os

    os.environ["GLASS_GUIDANCE_VECTOR"] = "on" if path == "vector" else "off"


def kernel_run(law, veh, s0, dt, t_final=T_F, threads=None, path="vector"):
    """Tube-entry times of ``simulate_packed`` on ``path``; checks that path ran."""
    from glass_guidance.sim import simulate_packed

    use_path(path)
    res = simulate_packed(type(law), type(veh), law.params(), law.curve.params(), veh.params(),
                          s0, TUBE, t_final, dt, speed=V, threads=threads)
    ran = res.info.extra.get("path", "scalar")
    assert ran == path, f"asked for the {path} path, {ran} ran ({res.info.extra})"
    return res.metrics["tube_entry_time_s"].to_numpy()


def ivp_loop(pos, crs, rtol: float, atol: float):
    """Plain solve_ivp: pure-Python GLASS (circle) + course loop, event |e| = ε."""
    from scipy.integrate import solve_ivp

    def rhs(t, s):
        x, y, chi = s
        d = math.hypot(x, y)
        g = math.atan2(y, x)
        lam_d = math.acos(-math.tanh(K_G * (d - R_D)))
        err = (g + lam_d - chi + math.pi) % (2 * math.pi) - math.pi
        w = min(max(K_CHI * err, -W_MAX), W_MAX)
        return [V * math.cos(chi), V * math.sin(chi), w]

    def entry(t, s):
        return abs(math.hypot(s[0], s[1]) - R_D) - TUBE

    entry.direction = -1
    out = np.full(len(pos), np.nan)
    for j, (p, c) in enumerate(zip(pos, crs, strict=True)):
        sol = solve_ivp(rhs, (0.0, T_F), [p[0], p[1], c], method="RK45", events=entry,
                        rtol=rtol, atol=atol)
        if sol.t_events[0].size:
            out[j] = sol.t_events[0][0]
    return out


def entry_error(t, ref):
    """|ΔT| per run (inf where only one of them enters), and the number where neither does."""
    both_nan = np.isnan(t) & np.isnan(ref)
    err = np.abs(t - ref)
    err[np.isnan(err) & ~both_nan] = np.inf
    return err[~both_nan], int(both_nan.sum())


def pct_line(err):
    p = np.percentile(err, [50, 90, 99, 99.9, 100])
    return ("p50 {:.2e} s, p90 {:.2e} s, p99 {:.2e} s, p99.9 {:.2e} s, max {:.2e} s; "
            "within 1 ms: {:.2f} %").format(*p, 100.0 * np.mean(err <= 1e-3))


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def simulate_memory(law, veh, pos, crs) -> None:
    """Peak memory of ``simulate`` with its default options on the given starts."""
    import tracemalloc

    from glass_guidance.sim import simulate

    before = rss_mb()
    tracemalloc.start()
    t0 = time.perf_counter()
    res = simulate(law, veh, pos, crs)
    wall = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"memory: simulate() on {len(pos)} course-loop runs (default options: "
          f"{res.info.t_final:g} s, dt {res.info.dt:g} s, record={res.records is not None}, "
          f"{res.info.extra.get('path')} path) in {wall:.2f} s: peak allocations "
          f"{peak / 2**20:.0f} MB, process peak RSS {rss_mb():.0f} MB (before {before:.0f} MB; "
          f"target < 500 MB)")


def memory_run(n: int, dt: float, t_final: float, chunk: int) -> None:
    spec = make_spec(n, dt, t_final)
    before = rss_mb()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_sweep(spec, tmp, chunk_size=chunk, progress=True)
        wall = time.perf_counter() - t0
        import pyarrow.parquet as pq

        rows = pq.read_metadata(f"{tmp}/runs.parquet").num_rows
    print(f"memory: {n} runs streamed ({rows} rows in runs.parquet, {t_final:g} s each, "
          f"chunk {chunk}) in {wall:.1f} s (compute {res.wall_s:.1f} s); peak RSS "
          f"{rss_mb():.0f} MB (before the sweep {before:.0f} MB)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--dt", type=float, default=0.05,
                    help="RK4 step [s] (k_chi dt = 2.5, inside RK4's real stability bound 2.79)")
    ap.add_argument("--ref-factor", type=int, default=8, help="reference step = dt / factor")
    ap.add_argument("--ref-runs", type=int, default=10_000)
    ap.add_argument("--ivp-runs", type=int, default=40)
    ap.add_argument("--ivp-rtol", type=float, nargs="+", default=[1e-5, 1e-6, 1e-7, 1e-8],
                    help="solve_ivp tolerances (rtol = atol), one timed loop each")
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions (best reported)")
    ap.add_argument("--memory", type=int, default=0, help="also stream an N-run sweep")
    ap.add_argument("--memory-t-final", type=float, default=2.0)
    ap.add_argument("--memory-chunk", type=int, default=5000)
    ap.add_argument("--only-memory", action="store_true")
    a = ap.parse_args()
    import os

    print(f"cores: {os.cpu_count()} (kernel threads: one per core), runs: {a.runs}, "
          f"dt = {a.dt} s, t_final = {T_F} s, load average {os.getloadavg()[0]:.2f}")
    spec = make_spec(a.runs, a.dt)
    t0 = time.perf_counter()
    compute_runs(make_spec(4, a.dt), np.arange(4))
    print(f"compile/warm-up: {time.perf_counter() - t0:.2f} s (excluded below)")
    if a.only_memory:
        memory_run(a.memory, a.dt, a.memory_t_final, a.memory_chunk)
        return

    idx = np.arange(a.runs)
    law, veh, s0, pos, crs = packed_inputs(spec, idx)
    for path in PATHS:  # compile both (excluded from the timings)
        t0 = time.perf_counter()
        kernel_run(law, veh, s0[:4], a.dt, path=path)
        print(f"  {path} path compile/warm-up: {time.perf_counter() - t0:.2f} s")
    use_path("vector")
    simulate_memory(law, veh, pos, crs)  # first: the process's peak RSS is still its own
    k_best, r_best, t_kernel, per_stage = {}, {}, {}, {}
    n1 = min(2000, a.runs)
    n_stages = n1 * 4 * math.ceil(T_F / a.dt - 1e-9)
    for path in PATHS:
        kt, rt = [], []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            t_kernel[path] = kernel_run(law, veh, s0, a.dt, path=path)
            kt.append(time.perf_counter() - t0)
            use_path(path)
            t0 = time.perf_counter()
            table = compute_runs(spec, idx).table
            rt.append(time.perf_counter() - t0)
        t_sweep = table["tube_entry_time_s"].to_numpy()
        assert np.array_equal(t_sweep, t_kernel[path], equal_nan=True), \
            "runner and kernel disagree"
        k_best[path], r_best[path] = min(kt), min(rt)
        ks = ", ".join(f"{x:.2f}" for x in kt)
        rs = ", ".join(f"{x:.2f}" for x in rt)
        all_stages = a.runs * 4 * math.ceil(T_F / a.dt - 1e-9)
        print(f"{path} path: wall time, {a.runs} runs (best of {a.repeat}): kernel "
              f"{k_best[path]:.3f} s ({ks}) = {k_best[path] / all_stages * 1e9:.1f} ns per RK4 "
              f"stage on {os.cpu_count()} threads, sweep runner {r_best[path]:.3f} s ({rs})")
        print(f"  status: {table['status'].value_counts().to_dict()}, entered the tube: "
              f"{np.isfinite(t_sweep).sum()} of {a.runs}")
        t1, c1 = [], []
        for _ in range(a.repeat):
            t0, c0 = time.perf_counter(), time.thread_time()
            kernel_run(law, veh, s0[:n1], a.dt, threads=1, path=path)
            t1.append(time.perf_counter() - t0)
            c1.append(time.thread_time() - c0)
        per_stage[path] = min(c1) / n_stages * 1e9
        print(f"  one thread, {n1} runs (best of {a.repeat}): {min(t1):.3f} s wall = "
              f"{min(t1) / n_stages * 1e9:.1f} ns per RK4 stage; CPU time {min(c1):.3f} s = "
              f"{per_stage[path]:.1f} ns per stage (CPU time leaves out waiting for the core, "
              "not a busy sibling hyperthread: read it with the load average)")
    d = np.abs(t_kernel["vector"] - t_kernel["scalar"])
    same_nan = np.array_equal(np.isnan(t_kernel["vector"]), np.isnan(t_kernel["scalar"]))
    print(f"vector vs scalar path, {a.runs} runs: max |dT entry| "
          f"{np.nanmax(d) if np.isfinite(d).any() else 0.0:.1e} s, the same runs enter: "
          f"{same_nan}")

    nref = min(a.ref_runs, a.runs)
    t0 = time.perf_counter()
    ref = kernel_run(law, veh, s0[:nref], a.dt / a.ref_factor, path="scalar")
    tref = time.perf_counter() - t0
    print(f"accuracy vs dt/{a.ref_factor} = {a.dt / a.ref_factor:g} s reference (scalar path) "
          f"over {nref} runs (ref took {tref:.1f} s):")
    within, err = {}, {}
    for path in PATHS:
        err[path], neither = entry_error(t_kernel[path][:nref], ref)
        within[path] = 100.0 * np.mean(err[path] <= 1e-3)
        print(f"  {path}: " + pct_line(err[path]) + f" ({neither} never enter in either)")
    nconv = min(500, nref)
    ref2 = kernel_run(law, veh, s0[:nconv], a.dt / (2 * a.ref_factor), path="scalar")
    cerr, _ = entry_error(ref[:nconv], ref2)
    print(f"  reference convergence (dt/{a.ref_factor} vs dt/{2 * a.ref_factor}, {nconv} runs):"
          f" max {np.max(cerr):.1e} s")

    m = min(a.ivp_runs, a.runs, nref)
    print(f"solve_ivp (RK45, pure-Python RHS, event |e| = eps, 60 s) over the first {m} runs, "
          f"against the same reference (vector kernel: p90 "
          f"{np.percentile(err['vector'], 90):.1e} s):")
    ratio: dict[tuple[str, float], float] = {}
    for rtol in a.ivp_rtol:
        t0 = time.perf_counter()
        t_ivp = ivp_loop(pos[:m], crs[:m], rtol, rtol)
        per_ivp = (time.perf_counter() - t0) / m
        ierr, _ = entry_error(t_ivp, ref[:m])
        fin = ierr[np.isfinite(ierr)]
        missed = int(np.sum(ierr > 1e-3))
        parts = []
        for path in PATHS:
            ratio[path, rtol] = per_ivp / (k_best[path] / a.runs)
            parts.append(f"{path} {ratio[path, rtol]:.0f}x kernel, "
                         f"{per_ivp / (r_best[path] / a.runs):.0f}x sweep runner")
        print(f"  rtol = atol = {rtol:g}: {per_ivp * 1e3:.1f} ms/run; |dT| p50 "
              f"{np.median(fin):.1e} s, p90 {np.percentile(fin, 90):.1e} s; misses 1 ms on "
              f"{missed} of {m}; ratio " + "; ".join(parts))
    print("  (solve_ivp's misses are grazing entries inside one of its steps: its sign-change "
          "event detection cannot see them)")
    # the targets are for its 10,000 runs; other --runs print the figures only
    full = a.runs == 10_000 and nref == a.runs

    def verdict(ok: bool) -> str:
        return ("met" if ok else "NOT met") if full else "n/a, not the 10,000-run benchmark"

    loose = max(a.ivp_rtol)
    tight = min(a.ivp_rtol)
    v = "vector"
    print(f"summary (vector path; scalar path in brackets): kernel {k_best[v]:.3f} s "
          f"[{k_best['scalar']:.2f} s] for {a.runs} runs (target <= 0.5 s: "
          f"{verdict(k_best[v] <= 0.5)}); sweep runner {r_best[v]:.3f} s "
          f"[{r_best['scalar']:.2f} s]; {within[v]:.2f} % [{within['scalar']:.2f} %] within 1 ms "
          f"(target 99 %: {verdict(within[v] >= 99.0)}); one thread {per_stage[v]:.1f} ns "
          f"[{per_stage['scalar']:.0f} ns] per stage (target <= 15 ns: "
          f"{verdict(per_stage[v] <= 15.0)}; vector/scalar per stage "
          f"{per_stage['scalar'] / per_stage[v]:.1f}x, which other load moves less); "
          f"ratio {ratio[v, loose]:.0f}x "
          f"[{ratio['scalar', loose]:.0f}x] against rtol {loose:g} (target >= 1000x: "
          f"{verdict(ratio[v, loose] >= 1000)}), {ratio[v, tight]:.0f}x "
          f"[{ratio['scalar', tight]:.0f}x] against rtol {tight:g} (target >= 2000x: "
          f"{verdict(ratio[v, tight] >= 2000)})")
    if a.memory:
        memory_run(a.memory, a.dt, a.memory_t_final, a.memory_chunk)


if __name__ == "__main__":
    main()
