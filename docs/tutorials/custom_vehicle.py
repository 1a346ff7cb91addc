"""Tutorial: add your own vehicle model, register it, and fly GLASS on it through a scenario.

The vehicle: a first-order speed loop plus a rate-limited first-order course loop,

    ẋ = v cos χ,   ẏ = v sin χ,
    χ̇ = sat(χ̇_d + k_χ·wrap(χ_d − χ), ω_max)      (course loop with feed-forward)
    v̇ = (V − v) / τ_v                            (speed loop towards the nominal speed V)

starting at speed ``v0``. State ``[x, y, chi, v]``; one auxiliary output, the speed, gives a
per-run metric (the lowest speed flown).

Run it from the repository root: ``python docs/tutorials/custom_vehicle.py``.
"""

# --8<-- [start:vehicle]
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np

from glass_guidance.core.angles import saturate, wrap_angle
from glass_guidance.core.plugin import check_params, param
from glass_guidance.vehicles import VEHICLES, AuxMetric, Vehicle
from glass_guidance.vehicles.base import U_CHI_D, U_RATE, U_RATE_NATIVE


@nb.njit(cache=True)  # pose(vp, s) -> (x, y, course, ground speed) that the law sees
def speed_course_pose(vp, s):
    return s[0], s[1], s[2], s[3]


@nb.njit(cache=True)  # rhs(vp, t, s, u, sdot, aux) -> (turn rate, 1.0 if rate-limited else 0.0)
def speed_course_rhs(vp, t, s, u, sdot, aux):
    v_nom, k_chi, w_max, tau_v = vp[0], vp[1], vp[2], vp[3]
    if u[U_RATE_NATIVE] > 0.5:  # a rate law (L1, NPFG) commands the turn rate itself
        raw = u[U_RATE]
    else:
        raw = u[U_RATE] + k_chi * wrap_angle(u[U_CHI_D] - s[2])
    w = saturate(raw, w_max)
    sdot[0] = s[3] * math.cos(s[2])
    sdot[1] = s[3] * math.sin(s[2])
    sdot[2] = w
    sdot[3] = (v_nom - s[3]) / tau_v
    aux[0] = s[3]
    return w, 1.0 if abs(raw) >= w_max else 0.0


@VEHICLES.register
@dataclass(frozen=True)
class SpeedCourseLoop(Vehicle):
    """First-order speed loop (τ_v, from ``v0``) and rate-limited course loop with feed-forward."""

    speed: float = param(20.0, unit="m/s", gt=0, doc="nominal speed V")
    v0: float = param(10.0, unit="m/s", gt=0, doc="initial speed")
    tau_v: float = param(3.0, unit="s", gt=0, doc="speed-loop time constant")
    k_chi: float = param(5.0, unit="1/s", gt=0, doc="course-loop gain")
    omega_max: float = param(0.5, unit="rad/s", gt=0, doc="turn-rate limit")

    name: ClassVar[str] = "speed-course-loop"
    pose_kernel: ClassVar[Any] = speed_course_pose
    rhs_kernel: ClassVar[Any] = speed_course_rhs
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "chi", "v")
    packed_layout: ClassVar[tuple[str, ...]] = ("speed", "k_chi", "omega_max", "tau_v")
    aux_names: ClassVar[tuple[str, ...]] = ("speed",)
    aux_metrics: ClassVar[tuple[AuxMetric, ...]] = (AuxMetric("min_speed_m_s", ("speed",), "min"),)
    uses_geometry: ClassVar[bool] = False  # rhs never reads e, γ, d, r' from u

    def __post_init__(self) -> None:
        check_params(self)

    def params(self) -> np.ndarray:
        """Packed parameters, in the order of ``packed_layout``."""
        return np.array([self.speed, self.k_chi, self.omega_max, self.tau_v], dtype=float)

    def initial_state(self, position, course, course_command):
        """``[x, y, chi, v0]``."""
        return np.array([position[0], position[1], course, self.v0], dtype=float)

    def turn_rate_limit(self) -> float:
        """ω_max [rad/s]."""
        return float(self.omega_max)

    def stiffness_bound(self) -> float:
        """max(k_χ, 1/τ_v) [1/s]: the poles of the two loops (RK4 needs dt·bound <= 2.6)."""
        return max(float(self.k_chi), 1.0 / float(self.tau_v))
# --8<-- [end:vehicle]


def vehicle_line_count() -> int:
    """Lines of the vehicle above (kernels + class, blank lines included)."""
    text = open(__file__, encoding="utf-8").read()
    body = text.split("# --8<-- [start:vehicle]\n")[1].split("# --8<-- [end:vehicle]")[0]
    return len(body.splitlines())


def main() -> None:
    # --8<-- [start:use]
    from glass_guidance import Circle, CourseLoop, Glass, check_vehicle, simulate
    from glass_guidance.io.scenario import parse_scenario
    from glass_guidance.run import run_scenario

    # 0. the checker every vehicle of the package passes (state layout, initial state and pose,
    #    finite rhs on random states and inputs, rate flag, turn-rate limit, a trimmed GLASS
    #    orbit both ways, the declared stiffness bound against finite-difference Jacobians)
    report = check_vehicle(SpeedCourseLoop(), strict=True)
    print(f"check_vehicle: ok={report.ok}")

    # 1. through a scenario: the [vehicle] section is generated from the param() fields
    scenario = parse_scenario({
        "curve": {"type": "circle", "radius": 200.0},
        "guidance": {"law": "glass", "k": 0.02},
        "vehicle": {"model": "speed-course-loop", "speed": 20.0, "v0": 8.0, "tau_v": 4.0},
        "initial": {"position": [450.0, -250.0], "course_deg": 90.0},
        "run": {"t_final": 90.0, "tube": 0.5},
    })
    result = run_scenario(scenario)
    s = result.summary
    print(f"scenario run: status {s['status']}, tube entry {s['tube_entry_time_s']:.2f} s, "
          f"final error {s['final_error_m']:.2e} m, lowest speed {s['min_speed_m_s']:.2f} m/s, "
          f"peak turn rate {s['peak_turn_rate_rad_s']:.3f} rad/s")
    assert s["status"] == "ok" and abs(s["final_error_m"]) < 0.05
    assert s["peak_turn_rate_rad_s"] <= 0.5 + 1e-12
    assert abs(s["min_speed_m_s"] - 8.0) < 1e-12  # the speed only rises from v0
    ts = result.timeseries
    v_end = ts["state_v"].iloc[-1]
    assert abs(v_end - 20.0) < 20.0 * math.exp(-80.0 / 4.0)  # first-order: v → V

    # 2. a property to trust it: with v0 = V the speed stays V and the model is the package's
    #    course loop with feed-forward (the same ODE for χ and the position): the runs agree
    law = Glass(curve=Circle(radius=200.0), k=0.02)
    ours = simulate(law, SpeedCourseLoop(v0=20.0, k_chi=5.0), [450.0, -250.0], [1.5],
                    t_final=60.0, tube=0.5)
    ref = simulate(law, CourseLoop(k_chi=5.0, omega_max=0.5, feedforward=True),
                   [450.0, -250.0], [1.5], t_final=60.0, tube=0.5, dt=ours.info.dt)
    t_ours, t_ref = ours.metric("tube_entry_time_s")[0], ref.metric("tube_entry_time_s")[0]
    print(f"v0 = V: tube entry {t_ours:.6f} s, CourseLoop(feedforward) {t_ref:.6f} s")
    assert abs(t_ours - t_ref) < 1e-9
    # --8<-- [end:use]
    print(f"vehicle definition: {vehicle_line_count()} lines")


if __name__ == "__main__":
    main()
