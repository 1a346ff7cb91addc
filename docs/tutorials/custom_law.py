"""Tutorial: add your own guidance law, register it, and run it through a scenario.

The law: pure pursuit of a point on the tangent. Let F be the point of the standoff circle on
the line of sight (polar angle γ) and P the point a distance L ahead of F on the circle's
tangent there, in the orbit direction s. The law steers the course straight at P:

    χ_d = γ + atan2(s·L, r − d)                (the direction of P − p)

so that ḋ = V (r − d)/|P − p|: the range converges monotonically to r from anywhere except the
centre, and on the circle P − p is tangent, so the circle is invariant. Differentiating
ψ = atan2(s L, r − d) gives ψ̇ = s L ḋ / ((r − d)² + L²), so χ̇_d = γ̇ + s L ḋ/((r − d)² + L²).
Near the orbit ė ≈ −(V/L) e: the near-orbit rate is ρ = V/L.

Run it from the repository root: ``python docs/tutorials/custom_law.py``.
"""

# --8<-- [start:law]
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np

from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import polar_rates
from glass_guidance.laws import LAWS, GuidanceLaw


@nb.njit(cache=True)  # the kernel contract: (lp, cp, x, y, chi, speed, ideal) -> (chi_d, rate)
def tangent_pursuit_kernel(lp, cp, x, y, chi, speed, ideal):
    """Course at the point L ahead on the tangent; ``lp = [L, s]``, ``cp`` a packed circle."""
    lookahead, s = lp[0], lp[1]
    px, py = x - cp[1], y - cp[2]
    d = math.hypot(px, py)
    if d == 0.0:  # the line of sight is undefined at the centre: NaN marks it
        return math.nan, math.nan
    g = math.atan2(py, px)
    r_minus_d = cp[4] - d
    chi_d = g + math.atan2(s * lookahead, r_minus_d)
    if ideal:  # rate along the commanded course itself
        chi = chi_d
    ddot, gdot = polar_rates(chi, g, d, speed)
    return wrap_angle(chi_d), gdot + s * lookahead * ddot / (r_minus_d**2 + lookahead**2)


@LAWS.register
@dataclass(frozen=True)
class TangentPursuit(GuidanceLaw):
    """Pure pursuit of the point ``lookahead`` [m] ahead on the circle's tangent (circles)."""

    lookahead: float = param(100.0, unit="m", gt=0, doc="look-ahead distance L")

    name: ClassVar[str] = "tangent-pursuit"
    kernel: ClassVar[Any] = tangent_pursuit_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("L", "s")  # the entries of params()
    circle_only: ClassVar[bool] = True
    gain_field: ClassVar[str] = "lookahead"
    gain_bounds: ClassVar[tuple[float, float]] = (1.0, 2000.0)

    def near_orbit_rate(self, speed: float) -> float:
        """ρ = V / L [1/s]."""
        return float(speed) / self.lookahead

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):
        """L = V / ρ [m]."""
        return float(speed) / float(rate)

    def params(self) -> np.ndarray:
        """Packed parameters, in the order of ``packed_layout``."""
        return np.array([float(self.lookahead), float(self.direction)])
# --8<-- [end:law]


def law_line_count() -> int:
    """Lines of the law above (kernel + class, blank lines included)."""
    text = open(__file__, encoding="utf-8").read()
    body = text.split("# --8<-- [start:law]\n")[1].split("# --8<-- [end:law]")[0]
    return len(body.splitlines())


def main() -> None:
    # --8<-- [start:use]
    from glass_guidance import Circle, Kinematic, Nelson, check_law, simulate
    from glass_guidance.io.scenario import parse_scenario
    from glass_guidance.run import run_scenario

    # 1. the checker every law of the package passes (finite outputs, mirror symmetry, both
    #    directions, convergence from inside and outside)
    law = TangentPursuit(curve=Circle(radius=200.0), lookahead=80.0)
    report = check_law(law, strict=True)
    print(f"check_law: ok={report.ok}")

    # 2. a property to trust it: on a circle, λ = s(π/2 + atan(e/L)) is Nelson's field with
    #    k = 1/L, so both laws must command the same course and rate everywhere
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-600, 600, (2, 200))
    chi = rng.uniform(-math.pi, math.pi, 200)
    ours = law.command(x, y, chi, speed=20.0)
    nelson = Nelson(curve=Circle(radius=200.0), k=1 / 80.0).command(x, y, chi, speed=20.0)
    dchi = np.abs(wrap_angle(ours.course - nelson.course))
    assert dchi.max() < 1e-9 and np.allclose(ours.course_rate, nelson.course_rate, atol=1e-12)
    print(f"same as Nelson(k = 1/L): max course difference {dchi.max():.1e} rad")

    # 3. the registered law is a scenario-file law like any other: its section is generated
    #    from the param() fields (unknown keys and out-of-range values are rejected)
    scenario = parse_scenario({
        "curve": {"type": "circle", "radius": 200.0},
        "guidance": {"law": "tangent-pursuit", "lookahead": 80.0, "direction": "cw"},
        "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 5.0, "omega_max": 0.5,
                    "feedforward": True},
        "initial": {"position": [450.0, -250.0]},
        "run": {"t_final": 80.0, "tube": 0.5},
    })
    result = run_scenario(scenario)
    s = result.summary
    print(f"scenario run: status {s['status']}, tube entry {s['tube_entry_time_s']:.2f} s, "
          f"final error {s['final_error_m']:.2e} m, peak turn rate "
          f"{s['peak_turn_rate_rad_s']:.3f} rad/s")
    assert s["status"] == "ok" and abs(s["final_error_m"]) < 0.5
    # clockwise: the line-of-sight angle decreases along the run
    gamma = np.unwrap(result.timeseries["gamma"].to_numpy())
    assert gamma[-1] < gamma[0]

    # 4. near-orbit rate ρ = V/L, checked against a simulation: ė = −V e/√(e² + L²)
    res = simulate(law, Kinematic(speed=20.0), [[201.0, 0.0]], t_final=10.0, record=True)
    ts = res.run(0)
    rho_sim = -np.polyfit(ts["t"], np.log(ts["e"]), 1)[0]
    print(f"near-orbit rate: simulated {rho_sim:.4f} 1/s, declared "
          f"{law.near_orbit_rate(20.0):.4f} 1/s")
    assert abs(rho_sim / law.near_orbit_rate(20.0) - 1) < 1e-3
    # --8<-- [end:use]
    print(f"law definition: {law_line_count()} lines")


if __name__ == "__main__":
    main()
