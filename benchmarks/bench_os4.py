"""Benchmark: the 140 s OS4 paper scenario, compiled simulator vs plain SciPy ``solve_ivp``.

Scenario (paper, errata item 6): start (40, 0, 2) m at rest, r_d = 20 m, k_G = 0.08, CCW,
z_d = 10 m, the authors' cascade with phase lock, commanded U1..U4 applied (``mode="paper"``).

The baseline is the same model and cascade written directly in NumPy/``math`` (below) and
integrated with ``solve_ivp`` (RK45, rtol 1e-7, atol 1e-9 like the authors' ode45 call).
Both run in this process on one core; the script prints seconds per flight, the speed ratio,
the steady error of both, and the accuracy checks (halving dt; tightening rtol tenfold). It also
times the improved cascade (``mode="improved"``, its default step) on the same flight, and the
fixed Python cost of one ``simulate`` call (a one-step flight), which the per-flight figures
include.

Usage: ``python benchmarks/bench_os4.py [--dt 0.05] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.sim.simulate import simulate
from glass_guidance.vehicles.os4 import OS4

T_FINAL = 140.0
START = (40.0, 0.0, 2.0)
WINDOW = 20.0


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _sat(v: float, lim: float) -> float:
    return max(-lim, min(lim, v))


def make_numpy_rhs(v: OS4, rd: float = 20.0, kg: float = 0.08):
    """Paper-mode OS4 + GLASS cascade as a plain Python/NumPy right-hand side (18 states; the
    improved cascade's three command-rate filters rest in paper mode)."""
    m, g, ix, iy, iz, arm = v.mass, v.gravity, v.ixx, v.iyy, v.izz, v.arm
    b, dd, jr, wmax = v.thrust_factor, v.drag_factor, v.rotor_inertia, v.omega_max
    kpp, kdp, kpt, kdt = v.attitude_gains()
    alloc = np.linalg.inv(np.array([[b, b, b, b], [0, -b, 0, b], [-b, 0, b, 0],
                                    [-dd, dd, -dd, dd]]))
    phmax, thmax = math.radians(v.phi_max_deg), math.radians(v.theta_max_deg)

    def rhs(t, s):
        x, y, z, vx, vy, vz, phi, th, psi, p, q, r, chi, chif, xi = s[:15]
        d = math.hypot(x, y)
        gam = math.atan2(y, x)
        e = d - rd
        chi_d = gam + math.acos(-math.tanh(kg * e))
        fdot = _wrap(chi_d - chif) / v.tau_filter
        chi_dot = _sat(v.k_chi * _wrap(chif - chi), v.omega_course_max)
        cg, sg = math.cos(gam), math.sin(gam)
        gdot = (cg * vy - sg * vx) / d
        xidot = gdot - v.speed / rd
        vt = min(max(v.speed - v.k_gamma * rd * _wrap(xi), v.v_min), v.v_max)
        a = v.k_v * (np.array([vt * math.cos(chi), vt * math.sin(chi)]) - v.resolved_k_rad * e
                     * np.array([cg, sg]) - np.array([vx, vy]))
        an = np.linalg.norm(a)
        if an > v.a_max:
            a *= v.a_max / an
        cpsi, spsi = math.cos(psi), math.sin(psi)
        th_d = _sat((a[0] * cpsi + a[1] * spsi) / g, thmax)
        ph_d = _sat((a[0] * spsi - a[1] * cpsi) / g, phmax)
        u1 = max(m * (g + v.k_z * (v.target_altitude - z) - v.k_vz * vz), 0.0)
        u2 = ix / arm * (kpp * (ph_d - phi) - kdp * p - q * r * (iy - iz) / ix)
        u3 = iy / arm * (kpt * (th_d - th) - kdt * q - p * r * (iz - ix) / iy)
        u4 = iz * (v.kp_psi * _wrap(chi - psi) - v.kd_psi * r - p * q * (ix - iy) / iz)
        om = np.sqrt(np.clip(alloc @ np.array([u1, u2, u3, u4]), 0.0, wmax * wmax))
        om_r = om[0] - om[1] + om[2] - om[3]
        f = u1 / m
        return [vx, vy, vz,
                (math.cos(phi) * math.sin(th) * cpsi + math.sin(phi) * spsi) * f,
                (math.cos(phi) * math.sin(th) * spsi - math.sin(phi) * cpsi) * f,
                -g + math.cos(phi) * math.cos(th) * f,
                p, q, r,
                q * r * (iy - iz) / ix - jr / ix * q * om_r + arm / ix * u2,
                p * r * (iz - ix) / iy + jr / iy * p * om_r + arm / iy * u3,
                p * q * (ix - iy) / iz + u4 / iz,
                chi_dot, fdot, xidot, 0.0, 0.0, 0.0]

    return rhs


def solve_ivp_flight(v: OS4, s0: np.ndarray, rtol: float) -> tuple[float, float]:
    """One flight with solve_ivp; returns (seconds, steady error [m])."""
    rhs = make_numpy_rhs(v)
    t_eval = np.linspace(T_FINAL - WINDOW, T_FINAL, 401)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, T_FINAL), s0, method="RK45", rtol=rtol, atol=rtol * 1e-2,
                    t_eval=t_eval)
    el = time.perf_counter() - t0
    ess = float(np.mean(np.abs(np.hypot(sol.y[0], sol.y[1]) - 20.0)))
    return el, ess


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=0.05, help="RK4 step [s]")
    ap.add_argument("--repeat", type=int, default=20, help="timed compiled flights")
    args = ap.parse_args()

    law = Glass(Circle(radius=20.0), k=0.08)
    veh = OS4(mode="paper")

    def fly(dt: float):
        return simulate(law, veh, [START], t_final=T_FINAL, tube=0.5, dt=dt, record=False,
                        steady_window=WINDOW)

    t0 = time.perf_counter()
    fly(args.dt)
    print(f"compile + first flight: {time.perf_counter() - t0:.2f} s")
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = fly(args.dt)
        times.append(time.perf_counter() - t0)
    ours = float(np.median(times))
    ess = float(res.metrics["steady_state_error_m"][0])
    ef = float(res.metrics["final_error_m"][0])
    ess_half = float(fly(args.dt / 2).metrics["steady_state_error_m"][0])
    print(f"compiled RK4, dt = {args.dt:g} s, one core: median {ours * 1e3:.2f} ms per 140 s "
          f"flight (min {min(times) * 1e3:.2f} ms), {T_FINAL / ours:,.0f}x real time")
    print(f"  standoff error at 140 s {ef:.5f} m (authors' code: 0.281 m); "
          f"steady error (mean |e|, last {WINDOW:g} s) {ess:.6f} m")
    change = abs(ess - ess_half)
    print(f"  halving dt to {args.dt / 2:g} s changes the steady error by {change:.2e} m "
          f"({'<' if change < 1e-4 else '>='} 1e-4 m)")

    imp = OS4()
    imp_times = []
    simulate(law, imp, [START], t_final=T_FINAL, tube=0.5, record=False)
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        simulate(law, imp, [START], t_final=T_FINAL, tube=0.5, record=False)
        imp_times.append(time.perf_counter() - t0)
    one = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        simulate(law, veh, [START], t_final=args.dt, tube=0.5, dt=args.dt, record=False)
        one.append(time.perf_counter() - t0)
    print(f"improved cascade, dt = {imp.default_dt():.4g} s: median "
          f"{float(np.median(imp_times)) * 1e3:.2f} ms per 140 s flight "
          f"(min {min(imp_times) * 1e3:.2f} ms); fixed cost of one simulate call "
          f"{float(np.median(one)) * 1e3:.2f} ms")

    from glass_guidance.sim.simulate import initial_states

    s0 = initial_states(law, veh, [START])[0]
    t_ivp, ess_ivp = solve_ivp_flight(veh, s0, 1e-7)
    t_ivp2, ess_ivp2 = solve_ivp_flight(veh, s0, 1e-8)
    print(f"solve_ivp RK45 (NumPy rhs), rtol 1e-7: {t_ivp:.3f} s per flight, steady error "
          f"{ess_ivp:.6f} m; rtol 1e-8: {t_ivp2:.3f} s, "
          f"changes it by {abs(ess_ivp - ess_ivp2):.2e} m")
    print(f"  compiled vs solve_ivp steady error: |diff| = {abs(ess - ess_ivp):.2e} m")
    print(f"speed-up vs solve_ivp (rtol 1e-7): {t_ivp / ours:.0f}x "
          f"(target >= 50x; per flight <= 0.02 s: {'yes' if ours <= 0.02 else 'no'})")


if __name__ == "__main__":
    main()
