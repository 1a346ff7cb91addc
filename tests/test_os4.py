"""OS4 6-DOF quadrotor: plant physics, sign convention, validation, and closed-loop flights."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.sim.compose import vehicle_rhs
from glass_guidance.vehicles import OS4
from glass_guidance.vehicles.os4_control import AUX_NAMES, N_PARAMS
from glass_guidance.vehicles.os4_controller import OS4Controller, guidance_input
from glass_guidance.vehicles.os4_model import (
    N_STATE,
    P_ROTOR,
    S_P,
    S_PHI,
    S_Q,
    S_R,
    S_TH,
    S_VX,
    S_VY,
    S_VZ,
    S_Z,
    allocate,
    plant_rhs,
    residual_speed,
    rotor_forces,
    rotor_plant_rhs,
)

#: rotor spin directions about +z_body under the module's convention (1, 3 CCW; 2, 4 CW)
SPIN = np.array([1.0, -1.0, 1.0, -1.0])


def _vp(**kw) -> np.ndarray:
    return OS4(**kw).params()


def _deriv(vp, s, w):
    sdot = np.zeros(N_STATE)
    rotor_plant_rhs(vp, s, *map(float, w), sdot)
    return sdot


def test_params_pack_length():
    assert OS4().params().size == N_PARAMS
    assert len(AUX_NAMES) == len(set(AUX_NAMES))


def test_hover_is_equilibrium():
    v = OS4()
    vp = v.params()
    w = v.hover_speed()
    assert w == pytest.approx(math.sqrt(0.24 * 9.81 / (4 * 3e-6)))
    s = np.zeros(N_STATE)
    s[S_Z] = 10.0
    sdot = _deriv(vp, s, [w] * 4)
    assert np.max(np.abs(sdot[:12])) < 1e-12
    # 1 % more thrust climbs, 1 % less sinks
    assert _deriv(vp, s, [1.01 * w] * 4)[S_VZ] > 0.1
    assert _deriv(vp, s, [0.99 * w] * 4)[S_VZ] < -0.1


@pytest.mark.parametrize("attitude", [(0.0, 0.0, 0.0), (0.3, -0.4, 2.0)])
def test_rotors_off_free_fall(attitude):
    vp = _vp()
    s = np.zeros(N_STATE)
    s[S_PHI], s[S_TH], s[8] = attitude
    sdot = _deriv(vp, s, [0.0] * 4)
    assert sdot[S_VZ] == pytest.approx(-9.81, abs=1e-12)
    assert sdot[S_VX] == 0.0 and sdot[S_VY] == 0.0
    assert np.all(sdot[S_P:S_R + 1] == 0.0)


def test_allocation_round_trip():
    vp = _vp()
    u = (2.6, 0.012, -0.008, 0.0021)
    q = allocate(vp, *u)
    assert min(q) > 0
    back = rotor_forces(vp, *np.sqrt(q))
    np.testing.assert_allclose(back, u, rtol=1e-12)


def test_yaw_torque_and_gyro_signs_are_physical():
    """Plant torques equal first-principles torques for spins SPIN (one consistent convention)."""
    ix = iy = iz = 3.0e-3  # isotropic: no Euler coupling terms, isolates rotor effects
    v = OS4(ixx=ix, iyy=iy, izz=iz)
    vp = v.params()
    b, d, jr, arm = v.thrust_factor, v.drag_factor, v.rotor_inertia, v.arm
    w = np.array([430.0, 470.0, 455.0, 410.0])
    omega = np.array([0.7, -1.3, 0.4])  # body rates p, q, r
    s = np.zeros(N_STATE)
    s[S_P], s[S_Q], s[S_R] = omega
    sdot = _deriv(vp, s, w)
    # first principles: drag reaction opposite to each rotor's spin; rotor momentum along z_body
    tau_yaw = -np.sum(SPIN * d * w**2)
    h = np.array([0.0, 0.0, jr * np.sum(SPIN * w)])
    tau_gyro = -np.cross(omega, h)
    thrust = b * w**2
    tau_roll = arm * (thrust[3] - thrust[1])
    tau_pitch = arm * (thrust[2] - thrust[0])
    expected = np.array([tau_roll + tau_gyro[0], tau_pitch + tau_gyro[1], tau_yaw + tau_gyro[2]])
    np.testing.assert_allclose(sdot[S_P:S_R + 1] * np.array([ix, iy, iz]), expected, rtol=1e-12)
    assert residual_speed(*w) == pytest.approx(np.sum(SPIN * w))
    # allocation agrees: a positive yaw command speeds up rotors 2 and 4 and yaws CCW
    q = np.array(allocate(vp, 2.4, 0.0, 0.0, 1e-3))
    assert q[1] > q[0] and q[3] > q[2]
    assert _deriv(vp, np.zeros(N_STATE), np.sqrt(q))[S_R] > 0


def test_torque_free_body_conserves_angular_momentum():
    """U = 0, Ω_r = 0: |I ω| and ω·I ω stay constant (Euler's equations with ω = Euler rates)."""
    vp = _vp()
    inertia = vp[1:4]

    def f(t, y):
        s = np.zeros(N_STATE)
        s[S_PHI:S_PHI + 3] = y[:3]
        s[S_P:S_R + 1] = y[3:]
        sdot = np.zeros(N_STATE)
        plant_rhs(vp, s, 0.0, 0.0, 0.0, 0.0, 0.0, sdot)
        return np.concatenate([sdot[S_PHI:S_PHI + 3], sdot[S_P:S_R + 1]])

    y0 = np.array([0.0, 0.0, 0.0, 1.5, -0.8, 2.2])
    sol = solve_ivp(f, (0.0, 20.0), y0, rtol=1e-11, atol=1e-12, t_eval=np.linspace(0, 20, 50))
    w = sol.y[3:]
    mom = np.linalg.norm(inertia[:, None] * w, axis=0)
    energy = np.sum(inertia[:, None] * w * w, axis=0)
    assert np.ptp(w[0]) > 0.1  # the rates do change (not a trivial rotation)
    np.testing.assert_allclose(mom, mom[0], rtol=1e-8)
    np.testing.assert_allclose(energy, energy[0], rtol=1e-8)


def test_cascade_hover_on_station():
    """Paper cascade at rest on the orbit at z_d: thrust = weight, pitch toward the course."""
    v = OS4(mode="paper")
    s = np.zeros(N_STATE)
    s[S_Z] = v.target_altitude
    s[0] = 20.0
    s[8] = s[12] = s[13] = math.pi / 2  # psi, chi, chi_f tangent (CCW) at gamma = 0
    cmd = OS4Controller(v).command(s, guidance_input(math.pi / 2, 0.0, 0.0, 0.0, 20.0))
    assert cmd.thrust == pytest.approx(v.mass * v.gravity)
    assert cmd.setpoints["altitude_error"] == 0.0
    # the velocity loop asks for acceleration along the course (+y; at rest, V0 = 2 m/s):
    # pitch command theta_d = k_v V0 / g, no roll
    assert cmd.setpoints["theta_cmd"] == pytest.approx(2.5 * 2.0 / 9.81)
    assert cmd.setpoints["phi_cmd"] == pytest.approx(0.0, abs=1e-12)
    # the rotor commands carry that thrust and a nose-down pitch moment (U3 > 0: rotor 3 faster)
    q = np.square(cmd.rotor_speeds)
    assert v.thrust_factor * q.sum() == pytest.approx(cmd.thrust, rel=1e-12)
    assert cmd.moments[1] > 0 and q[2] > q[0]
    # the plant driven by that command: no vertical acceleration, the body starts pitching
    sdot = np.zeros(N_STATE)
    aux = np.zeros(len(AUX_NAMES))
    OS4.plant_kernel(v.params(), 0.0, s, cmd.actuator, sdot, aux)
    assert sdot[S_VZ] == pytest.approx(0.0, abs=1e-12)
    assert sdot[S_Q] > 0 and sdot[S_P] == pytest.approx(0.0, abs=1e-9)


def _random_states(rng, n):
    s = np.zeros((n, N_STATE))
    s[:, 0:3] = rng.uniform([-40, -40, 0], [40, 40, 15], (n, 3))
    s[:, 3:6] = rng.uniform(-3, 3, (n, 3))
    s[:, 6:8] = rng.uniform(-0.6, 0.6, (n, 2))
    s[:, 8] = rng.uniform(-math.pi, math.pi, n)
    s[:, 9:12] = rng.uniform(-1, 1, (n, 3))
    s[:, 12:14] = rng.uniform(-math.pi, math.pi, (n, 2))
    s[:, 14] = rng.uniform(-1, 1, n)
    s[:, 15:18] = rng.uniform(-0.3, 0.3, (n, 3))
    return s


@pytest.mark.parametrize("kw", [{"mode": "paper"}, {}, {"mode": "paper", "rotor_limits":
                                                        "saturated"}], ids=["paper", "improved",
                                                                            "paper-saturated"])
def test_composed_rhs_is_controller_then_plant(kw):
    """The simulator's rhs is the controller's command fed to the plant, nothing else: each
    writes only its own states and aux block, and the sum reproduces the composition."""
    v = OS4(**kw)
    vp = v.params()
    rhs = vehicle_rhs(OS4)
    rng = np.random.default_rng(7)
    for s in _random_states(rng, 20):
        d = math.hypot(s[0], s[1])
        g = math.atan2(s[1], s[0])
        u = guidance_input(g + 1.7, 0.05, d - 20.0, g, d, 0.0)
        sd = np.full(N_STATE, np.nan)
        aux = np.full(len(AUX_NAMES), np.nan)
        w, flag = rhs(vp, 0.0, s, u, sd, aux)
        cmd = OS4Controller(v).command(s, u)
        sd_p = np.full(N_STATE, np.nan)
        aux_p = np.full(len(AUX_NAMES), np.nan)
        lost = OS4.plant_kernel(vp, 0.0, s, cmd.actuator, sd_p, aux_p)
        assert lost == 0.0
        assert np.all(np.isnan(sd_p[12:])) and np.all(np.isfinite(sd_p[:12]))
        np.testing.assert_array_equal(sd[:12], sd_p[:12])
        np.testing.assert_array_equal(sd[12:], cmd.state_rates)
        n_plant = 9
        np.testing.assert_array_equal(aux[:n_plant], aux_p[:n_plant])
        assert np.all(np.isnan(aux_p[n_plant:]))
        np.testing.assert_array_equal(aux[n_plant:], list(cmd.setpoints.values()))
        assert (w, flag) == (cmd.turn_rate, 1.0 if cmd.rate_limited else 0.0)


def test_plant_rotor_limit_model():
    """Commands outside [Ω_min, Ω_max] are clipped; 'saturated' applies the clipped rotors'
    wrench, 'ideal-commands' the commanded U1..U4; the gyro term sees the clipped speeds."""
    s = np.zeros(N_STATE)
    s[S_P], s[S_Q] = 0.4, -0.3
    act = (2.9, 0.01, -0.02, 1e-3, 650.0, 420.0, -30.0, 500.0)
    realised = np.array([600.0, 420.0, 0.0, 500.0])
    for limits in ("saturated", "ideal-commands"):
        v = OS4(mode="paper", rotor_limits=limits)
        vp = v.params()
        assert vp[P_ROTOR] == (1.0 if limits == "saturated" else 0.0)
        sd = np.zeros(N_STATE)
        aux = np.zeros(len(AUX_NAMES))
        OS4.plant_kernel(vp, 0.0, s, act, sd, aux)
        np.testing.assert_array_equal(aux[1:5], realised)
        wrench = rotor_forces(vp, *realised) if limits == "saturated" else act[:4]
        np.testing.assert_allclose(aux[5:9], wrench, rtol=1e-15)
        ref = np.zeros(N_STATE)
        plant_rhs(vp, s, *wrench, residual_speed(*realised), ref)
        np.testing.assert_array_equal(sd[:12], ref[:12])
    # turned over: the plant says the flight is lost
    s[S_PHI] = 0.5 * math.pi
    assert OS4.plant_kernel(vp, 0.0, s, act, sd, aux) == -1.0


def _step_by_step(vehicle, law, start, t_final, dt):
    """Fly ``law`` with the controller and the plant called from Python (classical RK4)."""
    from glass_guidance.geometry.kernels import polar_state
    from glass_guidance.sim.simulate import initial_states
    from glass_guidance.vehicles.os4 import os4_pose

    ctrl = OS4Controller(vehicle)
    vp = vehicle.params()
    lp, cp = law.params(), law.curve.params()
    kernel = type(law).kernel

    def deriv(s):
        x, y, chi, spd = os4_pose(vp, s)
        chi_d, rate = kernel(lp, cp, x, y, chi, spd, False)
        d, g, e, _, r1, _ = polar_state(cp, x, y)
        cmd = ctrl.command(s, guidance_input(chi_d, rate, e, g, d, r1))
        sd = np.zeros(N_STATE)
        OS4.plant_kernel(vp, 0.0, s, cmd.actuator, sd, np.zeros(len(AUX_NAMES)))
        sd[12:] = cmd.state_rates
        return sd

    s = initial_states(law, vehicle, [start])[0]
    out = [s.copy()]
    for _ in range(int(round(t_final / dt))):
        k1 = deriv(s)
        k2 = deriv(s + 0.5 * dt * k1)
        k3 = deriv(s + 0.5 * dt * k2)
        k4 = deriv(s + 1.0 * dt * k3)
        s = s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out.append(s.copy())
    return np.array(out)


@pytest.mark.parametrize("mode", ["paper", "improved"])
def test_controller_and_plant_from_python_reproduce_simulate(mode):
    """The controller is usable on its own: a Python loop that calls it and the plant kernel
    at each Runge–Kutta stage flies the same trajectory as the compiled simulator."""
    from glass_guidance.sim.simulate import simulate

    veh = OS4(mode=mode)
    law = Glass(Circle(radius=20.0), k=0.08)
    dt, t_final = 0.05, 8.0
    ours = _step_by_step(veh, law, (40.0, 0.0, 2.0), t_final, dt)
    res = simulate(law, veh, [(40.0, 0.0, 2.0)], t_final=t_final, tube=0.5, dt=dt)
    ts = res.run(0)
    ref = np.column_stack([ts[f"state_{n}"] for n in OS4.state_names])
    assert ref.shape == ours.shape
    assert np.ptp(ref[:, 0]) > 5.0  # it did fly somewhere
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("mass", 0.0, "mass"),
        ("mass", -1.0, "mass"),
        ("ixx", 0.0, "ixx"),
        ("izz", -1e-3, "izz"),
        ("arm", 0.0, "arm"),
        ("omega_max", 400.0, "cannot lift"),
        ("target_altitude", math.nan, "target_altitude"),
        ("target_altitude", math.inf, "target_altitude"),
        ("mode", "fast", "mode"),
        ("rotor_limits", "none", "rotor_limits"),
    ],
)
def test_impossible_vehicles_rejected(field, value, match):
    with pytest.raises(ValueError, match=match) as info:
        OS4(**{field: value})
    assert "\n" not in str(info.value)


def test_parameters_are_declared_once():
    """Every field is a param() declaration; single-field checks come from it."""
    from dataclasses import fields

    from glass_guidance.core.plugin import param_fields

    decl = {pf.name: pf for pf in param_fields(OS4)}
    assert set(decl) == {f.name for f in fields(OS4)}
    assert [n for n, pf in decl.items() if not pf.info.scenario] == ["initial_altitude"]
    for name, pf in decl.items():
        for bad in ([pf.info.gt] if pf.info.gt is not None else []) + \
                ([pf.info.ge - 1.0] if pf.info.ge is not None else []) + \
                ([pf.info.lt] if pf.info.lt is not None else []):
            with pytest.raises(ValueError, match=name):
                OS4(**{name: bad})
        if pf.type in (float, float | None):
            with pytest.raises(ValueError, match=name):
                OS4(**{name: math.nan})
    with pytest.raises(ValueError, match="omega_min"):
        OS4(omega_min=600.0)
    with pytest.raises(ValueError, match="v_min"):
        OS4(v_min=5.0)


def test_aux_metrics_read_the_named_channels():
    """The declared metrics are the statistics of the channels they name (checked against the
    recorded series, sampled at every step)."""
    from glass_guidance.sim.simulate import simulate

    law = Glass(Circle(radius=20.0), k=0.08)
    res = simulate(law, OS4(mode="paper"), [(40.0, 0.0, 2.0)], t_final=20.0, tube=0.5,
                   dt=0.05, steady_window=5.0)
    m = res.metrics.iloc[0]
    ts = res.run(0)
    rotors = np.column_stack([ts[f"omega_{k}"] for k in range(1, 5)])
    assert m["peak_tilt_deg"] == pytest.approx(np.degrees(ts["tilt"].max()), rel=1e-12)
    assert m["peak_tilt_command_deg"] == pytest.approx(np.degrees(ts["tilt_cmd"].max()),
                                                       rel=1e-12)
    assert m["rotor_speed_max_rad_s"] == rotors.max() == 600.0  # clipped in the climb
    assert m["rotor_speed_min_rad_s"] == rotors.min()
    assert m["rotor_command_speed_max_rad_s"] == ts["omega_cmd_max"].max() > 600.0
    assert m["rotor_command_speed_min_rad_s"] == ts["omega_cmd_min"].min()
    assert m["rotor_saturated_fraction"] == pytest.approx(ts["rotor_saturated"].mean())
    assert 0.0 < m["rotor_saturated_fraction"] < 0.1
    last = ts["t"] >= 15.0 - 1e-9
    assert m["altitude_error_m"] == pytest.approx(np.abs(ts["altitude_error"][last]).mean(),
                                                  rel=1e-12)
    assert OS4(mode="paper").summary_labels() == {
        "os4_mode": "paper", "rotor_limits": "ideal-commands", "phase_lock": True}


def test_heavy_vehicle_rejected():
    with pytest.raises(ValueError, match="cannot lift"):
        OS4(mass=0.45)


def test_mode_defaults():
    assert OS4().resolved_rotor_limits == "saturated"
    assert OS4(mode="paper").resolved_rotor_limits == "ideal-commands"
    # improved mode flies the law's convergence: no radial correction, no phase lock
    assert (OS4().resolved_k_rad, OS4().resolved_phase_lock) == (0.0, False)
    assert (OS4(mode="paper").resolved_k_rad, OS4(mode="paper").resolved_phase_lock) == (0.8, True)
    assert OS4(k_rad=0.8, phase_lock=True).describe()["k_rad"] == 0.8
    assert OS4(mode="paper", k_rad=0.0).resolved_k_rad == 0.0
    assert OS4(mode="paper").attitude_gains() == (12.0, 6.0, 12.0, 6.0)
    assert OS4(mode="paper", rotor_limits="saturated").params()[P_ROTOR] == 1.0
    assert OS4(mode="paper").params()[P_ROTOR] == 0.0
    s0 = OS4().initial_state([40.0, 0.0, 2.0], 1.0, 1.2)
    assert s0[2] == 2.0 and s0[8] == 1.0 and s0[12] == 1.0 and s0[13] == 1.2
    assert OS4(initial_altitude=5.0).initial_state([1.0, 2.0], 0.0, 0.0)[2] == 5.0


def _fly(vehicle, starts, direction=1, t_final=140.0, dt=0.05):
    from glass_guidance.sim.simulate import simulate

    law = Glass(Circle(radius=20.0), k=0.08, direction=direction)
    return simulate(law, vehicle, starts, t_final=t_final, tube=0.5, dt=dt, record=True,
                    record_dt=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("direction", [1, -1])
def test_improved_orbit_converges_inside_outside(direction):
    from glass_guidance.analysis.closed_form import tube_entry_time

    starts = np.array([(40.0, 0.0, 2.0), (5.0, 0.0, 2.0), (-10.0, 35.0, 14.0), (0.5, -0.5, 10.0)])
    res = _fly(OS4(), starts, direction)
    m = res.metrics
    assert (m["status"] == "ok").all()
    assert (m["steady_state_error_m"] < 1e-3).all()
    # GLASS's own convergence: the closed form (at full speed from t = 0) plus the time the
    # vehicle needs to get up to speed from rest (and to climb: the tilt limit shares the thrust)
    closed = tube_entry_time(m["initial_error_m"], 0.08, 2.0, 0.5)
    late = m["tube_entry_time_s"] - closed
    assert (late > 0.0).all() and (late < 1.5).all(), late.tolist()
    for i in range(len(starts)):
        ts = res.run(i).to_pandas()
        last = ts[ts["t"] >= 120.0]
        assert np.abs(last["altitude_error"]).mean() < 1e-3
        # orbit direction: gamma advances with the sign of s
        assert np.sign(np.mean(np.diff(np.unwrap(last["gamma"])))) == direction
    tilt_cmd = res.aux_stats["tilt_cmd"][0]
    assert (tilt_cmd <= math.radians(40.0) + 1e-12).all()
    assert (res.aux_stats["omega_cmd_max"][0] <= 600.0).all()
    assert (res.aux_stats["omega_cmd_min"][1] >= 0.0).all()
    assert (res.aux_stats["rotor_saturated"][2] == 0.0).all()


@pytest.mark.slow
def test_paper_mode_reproduces_authors():
    start = [(40.0, 0.0, 2.0)]
    on = _fly(OS4(mode="paper"), start).metrics.iloc[0]
    off = _fly(OS4(mode="paper", phase_lock=False), start).metrics.iloc[0]
    assert on["final_error_m"] == pytest.approx(0.281, abs=0.02)
    assert off["final_error_m"] == pytest.approx(0.273, abs=0.02)
    assert on["tube_entry_time_s"] == pytest.approx(2.8, abs=0.3)
    # a standing bias, not a transient: the last 20 s sit at the same error
    assert on["steady_state_error_m"] == pytest.approx(on["final_error_m"], abs=1e-3)
    # the improved cascade removes it
    imp = _fly(OS4(), start).metrics.iloc[0]
    assert imp["steady_state_error_m"] < on["steady_state_error_m"] / 280.0


@pytest.mark.slow
def test_paper_mode_saturated_rotors_differ_only_in_transient():
    start = [(40.0, 0.0, 2.0)]
    ideal = _fly(OS4(mode="paper"), start)
    sat = _fly(OS4(mode="paper", rotor_limits="saturated"), start)
    # the authors' commands exceed the rotor limit during the climb ...
    assert ideal.aux_stats["omega_cmd_max"][0][0] > 600.0
    assert sat.aux_stats["omega_2"][0][0] <= 600.0
    # ... so the saturated body responds differently early, but the same standing bias remains
    assert sat.metrics["tube_entry_time_s"][0] != pytest.approx(
        ideal.metrics["tube_entry_time_s"][0], abs=1e-3)
    assert sat.metrics["final_error_m"][0] == pytest.approx(
        ideal.metrics["final_error_m"][0], abs=1e-3)


@pytest.mark.slow
def test_step_convergence():
    start = [(40.0, 0.0, 2.0)]
    a = _fly(OS4(mode="paper"), start, dt=0.05).metrics["steady_state_error_m"][0]
    b = _fly(OS4(mode="paper"), start, dt=0.025).metrics["steady_state_error_m"][0]
    assert abs(a - b) < 1e-4


# ----------------------------------------------------------------------------- scenario files
def _scenario(vehicle=None, position=(40.0, 0.0, 2.0)):
    return {
        "curve": {"type": "circle", "radius": 20.0},
        "guidance": {"law": "glass", "k": 0.08},
        "vehicle": {"model": "os4", **(vehicle or {})},
        "initial": {"position": list(position)},
        "run": {"t_final": 140.0, "tube": 0.5, "dt": 0.05},
    }


def test_scenario_builds_os4_with_paper_defaults():
    from glass_guidance.io.scenario import parse_scenario

    scn = parse_scenario(_scenario({"mode": "paper"}))
    _, veh = scn.build()
    assert isinstance(veh, OS4)
    assert veh.mode == "paper" and veh.resolved_rotor_limits == "ideal-commands"
    assert (veh.mass, veh.arm, veh.omega_max, veh.target_altitude) == (0.24, 0.20, 600.0, 10.0)
    pos, _ = scn.start()
    assert pos.tolist() == [40.0, 0.0, 2.0]
    # the resolved scenario round-trips
    assert parse_scenario(scn.to_dict()).build()[1] == veh


@pytest.mark.parametrize(
    ("vehicle", "position", "match"),
    [
        ({}, (40.0, 0.0), "initial.position"),
        ({"mass": 0.0}, (40.0, 0.0, 2.0), "vehicle.mass"),
        ({"ixx": -1.0}, (40.0, 0.0, 2.0), "vehicle.ixx"),
        ({"arm": 0.0}, (40.0, 0.0, 2.0), "vehicle.arm"),
        ({"omega_max": 400.0}, (40.0, 0.0, 2.0), "cannot lift"),
        ({"target_altitude": math.nan}, (40.0, 0.0, 2.0), "vehicle.target_altitude"),
        ({"target_altitude": math.inf}, (40.0, 0.0, 2.0), "vehicle.target_altitude"),
        ({"rotor_limits": "off"}, (40.0, 0.0, 2.0), "vehicle.rotor_limits"),
        ({"wings": 2}, (40.0, 0.0, 2.0), "vehicle.wings"),
    ],
)
def test_scenario_rejects_bad_os4(vehicle, position, match):
    from glass_guidance.io.scenario import ScenarioError, parse_scenario

    with pytest.raises(ScenarioError, match=match) as info:
        parse_scenario(_scenario(vehicle, position))
    assert "\n" not in str(info.value)


def test_os4_examples_load():
    from pathlib import Path

    from glass_guidance.io.scenario import load_scenario

    files = sorted((Path(__file__).parents[1] / "examples").glob("os4_*.toml"))
    assert len(files) >= 3
    modes = {load_scenario(f).build()[1].mode for f in files}
    assert modes == {"paper", "improved"}


@pytest.mark.slow
def test_run_scenario_summary_has_os4_metrics(tmp_path):
    import json

    from glass_guidance.io.scenario import parse_scenario
    from glass_guidance.run import run_scenario, write_run

    res = run_scenario(parse_scenario(_scenario({"mode": "paper"})))
    write_run(res, tmp_path, figure=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("steady_state_error_m", "altitude_error_m", "peak_tilt_deg",
                "rotor_speed_min_rad_s", "rotor_speed_max_rad_s", "rotor_saturated_fraction"):
        assert isinstance(summary[key], float), key
    assert summary["steady_state_error_m"] == pytest.approx(0.281, abs=0.02)
    assert summary["rotor_speed_max_rad_s"] == pytest.approx(600.0)  # clipped during the climb
    assert summary["rotor_command_speed_max_rad_s"] > 600.0  # the authors' commands exceed it
    assert 0.0 < summary["rotor_saturated_fraction"] < 0.05
    assert summary["altitude_error_m"] < 2e-3
    assert 40.0 < summary["peak_tilt_deg"] < 41.0


@pytest.mark.slow
def test_reproduce_section(tmp_path):
    from glass_guidance.reproduce.os4 import section

    md = section(tmp_path, False)
    assert md.count("**yes**") == 2 and "**NO**" not in md
    for name in ("os4_fig7_trajectory_3d", "os4_fig8_paper", "os4_fig8_improved"):
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 10_000
    assert (tmp_path / "runs" / "os4_modes.csv").exists()
