"""Benchmark: elementary functions on the scalar path, the C library's against the call-free ones.

What the scalar kernels (laws, curves, vehicles, the online update) should call. Each line
times one expression in a compiled loop over 10^6 arguments uniform in [−3, 3], summed in
order (a strict floating-point sum, so the loop is not vectorised and each call is paid as the
scalar integrator pays it): glibc's ``math.sin``/``cos``, ``atan2``, ``hypot``, ``acos`` of
``tanh``, against the call-free kernels of :mod:`glass_guidance.sim.fastmath` and the square
root of the squares' sum (:func:`glass_guidance.geometry.kernels.norm2`, what the kernels use
for a length). The loop with the argument alone is the baseline. It prints the best of
``--repeat`` passes in nanoseconds per element.

Usage: ``python benchmarks/bench_scalar_maths.py [--n 1000000] [--repeat 5]``
"""

from __future__ import annotations

import argparse
import math
import time

import numba as nb
import numpy as np

from glass_guidance.geometry.kernels import norm2
from glass_guidance.sim import fastmath as fm

#: (label, expression of x); ``fm`` is the call-free module, ``norm2`` the kernels' length
CASES = [
    ("the argument alone (the loop)", "x"),
    ("glibc sin(x) + cos(x)", "math.sin(x) + math.cos(x)"),
    ("fastmath sincos(x)", "_sum(fm.sincos(x))"),
    ("glibc atan2(x, 1.3)", "math.atan2(x, 1.3)"),
    ("fastmath atan2(x, 1.3)", "fm.atan2(x, 1.3)"),
    ("glibc hypot(x, 1.3)", "math.hypot(x, 1.3)"),
    ("norm2(x, 1.3)", "norm2(x, 1.3)"),
    ("glibc acos(-tanh(x))", "math.acos(-math.tanh(x))"),
    ("fastmath acos(-tanh(x))", "fm.acos(-fm.tanh(x))"),
]


@nb.njit(inline="always")
def _sum(pair):
    return pair[0] + pair[1]


def _loop(expr: str):
    src = ("@nb.njit\n"
           "def f(a):\n"
           "    acc = 0.0\n"
           "    for i in range(a.size):\n"
           "        x = a[i]\n"
           f"        acc += {expr}\n"
           "    return acc\n")
    namespace = {"nb": nb, "math": math, "fm": fm, "norm2": norm2, "_sum": _sum}
    exec(compile(src, f"<bench {expr}>", "exec"), namespace)  # noqa: S102
    return namespace["f"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="arguments per pass")
    ap.add_argument("--repeat", type=int, default=5, help="passes (the best is printed)")
    args = ap.parse_args()
    a = np.random.default_rng(0).uniform(-3.0, 3.0, args.n)
    for label, expr in CASES:
        f = _loop(expr)
        f(a[:10])  # compile
        best = math.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            f(a)
            best = min(best, time.perf_counter() - t0)
        print(f"{label:32s} {best / a.size * 1e9:6.1f} ns per element")


if __name__ == "__main__":
    main()
