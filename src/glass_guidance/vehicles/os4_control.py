"""OS4 autopilot cascade (the controller): course command -> velocity -> attitude -> rotors.

The controller maps the guidance input ``u`` (:mod:`glass_guidance.vehicles.base`: course
command ``u[0]`` and its rate ``u[1]``, standoff error ``u[3]``, LOS angle ``u[4]``, range
``u[5]``, r'(γ) ``u[6]``) and the vehicle state to an actuator command for the plant
(:mod:`glass_guidance.vehicles.os4_model`): commanded thrust and moments U1..U4 and commanded
rotor speeds Ω1..Ω4. It never calls the law and never integrates the rigid body; it owns the
state entries ``chi``, ``chi_f``, ``xi`` and ``rate_f1..3`` (it writes their derivatives) and
reads the plant's entries. :func:`os4_controller` is the compiled kernel,
:class:`~glass_guidance.vehicles.os4_controller.OS4Controller` its Python face,
:mod:`glass_guidance.sim.compose` joins it with the plant. Two modes:

``paper`` (mode 0) — the GLASS authors' published script:
  filtered command χ̇_f = wrap(χ_d − χ_f)/τ; χ̇ = sat(k_χ wrap(χ_f − χ), ω_max);
  v_ref = V_t t̂(χ) − k_rad e r̂(γ) with the phase-locked schedule
  V_t = sat(V0 − s k_γ r wrap(ξ), V_min, V_max), ξ̇ = γ̇ − s V0/r (so wrap(ξ) = wrap(γ − γ_ref),
  γ_ref = γ0 + s (V0/r) t); a = k_v (v_ref − v), |a| ≤ a_max; small-angle tilt inversion
  θ_d = (a_x cψ + a_y sψ)/g, φ_d = (a_x sψ − a_y cψ)/g, clipped; ψ_d = χ;
  U1 = max(m (g + k_z (z_d − z) − k_vz ż), 0); attitude PD with model inversion (Ω̂ = 0);
  the unconstrained allocation's rotor speeds are the command (the plant clips them).

``improved`` (mode 1) — the same structure with the steady-state biases removed, so that the
  vehicle flies the law's own convergence (by default without the radial correction and the
  phase lock, k_rad = 0, which the OS4 class resolves):
  rate feed-forward in the filter and the course loop (χ̇_f = χ̇_d + wrap(χ_d − χ_f)/τ,
  χ̇ = sat(χ̇_f + k_χ wrap(χ_f − χ), ω_max)); acceleration feed-forward a_ff = dv_ref/dt
  (centripetal V_t χ̇ n̂(χ), speed-schedule and radial-correction terms, with ė = ḋ − r'(γ) γ̇);
  vertical acceleration a_z = sat(k_z (z_d − z) − k_vz ż, a_z,max); the horizontal
  acceleration is limited so the thrust tilt stays within the tilt limit; exact thrust/tilt
  inversion U1 = m |a + g ẑ|, φ_d = asin(m (a_x sψ − a_y cψ)/U1),
  θ_d = atan((a_x cψ + a_y sψ)/(g + a_z));
  attitude feed-forward: the roll/pitch loops track φ_d, θ_d with their first and second
  derivatives fed forward (φ̈ = φ̈_d + k_p (φ_d − φ) + k_d (φ̇_d − φ̇)), the yaw loop with χ̇ and
  χ̈; the derivatives follow from those of the centripetal feed-forward,
  ȧ = V_t (χ̈ n̂ − χ̇² t̂), ä = V_t (χ⃛ n̂ − 3 χ̇ χ̈ t̂ − χ̇³ n̂), with χ̈ and χ⃛ from the course
  channel and the command's own χ̈_d, χ⃛_d estimated by three cascaded first-order filters of
  χ̇_d (time constant τ_d, states ``rate_f1..3``): with D_k the k-th filter's derivative,
  χ̈_d ≈ D1 + τ_d D2 + τ_d² D3 and χ⃛_d ≈ D2 + 2 τ_d D3, which cancel the filters' lag to
  O(τ_d³) and O(τ_d²). This is what makes a curve of varying curvature (ellipse, Lamé) flown
  as exactly as a circle: without it the attitude loops lag the changing bank angle by
  k_d/k_p and the standoff error settles at centimetres. The feed-forward is exact on the
  orbit, where the velocity, altitude, radial and phase terms are constant; it is off while
  an acceleration, tilt or course-rate limit is active;
  gyroscopic compensation with the allocated rotor speeds; a prioritising mixer (roll/pitch,
  then thrust, then yaw) whose rotor speeds, every one inside [Ω_min, Ω_max], are the command.

The direction s is read from the command: for GLASS sin(χ_d − γ) has the sign of s.

Wind (both modes, with ``wind_compensation`` on and a linear drag c > 0 in the plant): the
velocity loop adds the acceleration the drag takes away, (c/m)(v − w) with the known wind w,
so the commanded acceleration is what the body gets; in improved mode the attitude
feed-forward's jet carries its derivatives too ((c/m) v̇ ≈ (c/m) V_t χ̇ n̂ and the next). The
course the law commands is the ground velocity's direction, so the law itself needs no wind
correction on this vehicle.
"""

from __future__ import annotations

import math

import numba as nb

from glass_guidance.core.angles import saturate, sin_nonnegative, wrap_angle
from glass_guidance.geometry.kernels import norm2
from glass_guidance.vehicles.base import (
    U_CHI_D,
    U_D,
    U_E,
    U_GAMMA,
    U_R1,
    U_RATE,
    U_RATE_NATIVE,
)
from glass_guidance.vehicles.os4_model import (
    N_PLANT_AUX,
    N_PLANT_PARAMS,
    P_B,
    P_CDRAG,
    P_D,
    P_G,
    P_IX,
    P_IY,
    P_IZ,
    P_JR,
    P_L,
    P_M,
    P_WCOMP,
    P_WMAX,
    P_WMIN,
    P_WX,
    P_WY,
    PLANT_AUX_NAMES,
    PLANT_PARAM_NAMES,
    S_CHI,
    S_CHIF,
    S_P,
    S_PHI,
    S_PSI,
    S_Q,
    S_R,
    S_RF1,
    S_RF2,
    S_RF3,
    S_TH,
    S_VX,
    S_VY,
    S_VZ,
    S_XI,
    S_Z,
    WIND_PARAM_NAMES,
    allocate,
    clip,
    residual_speed,
)

__all__ = ["os4_controller", "AUX_NAMES", "CONTROL_AUX_NAMES", "CONTROL_PARAM_NAMES",
           "PARAM_NAMES", "N_PARAMS"]

#: the controller's block of the packed parameters (after the plant's), every ``None`` of
#: :class:`~glass_guidance.vehicles.os4.OS4` resolved; angles in radians, flags 1.0/0.0
CONTROL_PARAM_NAMES = ("target_altitude", "k_chi", "omega_course_max", "tau_filter", "speed",
                       "k_v", "a_max", "k_rad", "phi_max", "theta_max", "phase_lock", "k_gamma",
                       "v_min", "v_max", "k_z", "k_vz", "kp_phi", "kd_phi", "kp_theta",
                       "kd_theta", "kp_psi", "kd_psi", "improved", "az_max", "yaw_accel_max",
                       "tau_derivative")
(C_ZD, C_KCHI, C_OMAX, C_TAU, C_V0, C_KV, C_AMAX, C_KRAD, C_PHIMAX, C_THMAX, C_PL, C_KGAM,
 C_VMIN, C_VMAX, C_KZ, C_KVZ, C_KPPHI, C_KDPHI, C_KPTH, C_KDTH, C_KPPSI, C_KDPSI, C_MODE,
 C_AZMAX, C_YAWACC, C_TAUD) = range(N_PLANT_PARAMS, N_PLANT_PARAMS + 26)
#: names of every packed OS4 parameter, in order (plant block, controller block, wind block)
PARAM_NAMES = PLANT_PARAM_NAMES + CONTROL_PARAM_NAMES + WIND_PARAM_NAMES
N_PARAMS = len(PARAM_NAMES)

#: auxiliary outputs of the controller (after the plant's block): roll/pitch/yaw commands [rad],
#: largest commanded |roll| or |pitch| [rad], smallest/largest rotor speed the unconstrained
#: allocation asked for [rad/s] (signed √Ω²), 1.0 when that left [Ω_min, Ω_max], z − z_d [m]
CONTROL_AUX_NAMES = ("phi_cmd", "theta_cmd", "psi_cmd", "tilt_cmd", "omega_cmd_min",
                     "omega_cmd_max", "rotor_saturated", "altitude_error")
(A_PHID, A_THD, A_PSID, A_TILTC, A_WCMIN, A_WCMAX, A_RSAT, A_ZERR) = range(
    N_PLANT_AUX, N_PLANT_AUX + len(CONTROL_AUX_NAMES))
#: the OS4's auxiliary outputs: the plant's block, then the controller's
AUX_NAMES = PLANT_AUX_NAMES + CONTROL_AUX_NAMES


@nb.njit(cache=True)
def _ssqrt(q):
    """Signed square root: the 'rotor speed' of a requested Ω² (negative if Ω² < 0)."""
    return math.sqrt(q) if q >= 0.0 else -math.sqrt(-q)


@nb.njit(cache=True)
def _priority_mix(vp, u1, u2, u3, u4):
    """Squared rotor speeds inside [Ω_min², Ω_max²]: roll/pitch first, then thrust, then yaw."""
    b = vp[P_B]
    d = vp[P_D]
    lo = vp[P_WMIN] * vp[P_WMIN]
    hi = vp[P_WMAX] * vp[P_WMAX]
    a = u1 / (4.0 * b)
    b2 = u2 / (2.0 * b)
    b3 = u3 / (2.0 * b)
    c = u4 / (4.0 * d)
    bm = max(abs(b2), abs(b3))
    half = 0.5 * (hi - lo)
    if bm > half:
        b2 *= half / bm
        b3 *= half / bm
        bm = half
    a = clip(a, lo + bm, hi - bm)
    c_lo = max(a + abs(b3) - hi, lo - a + abs(b2))
    c_hi = min(a - abs(b3) - lo, hi - a - abs(b2))
    c = clip(c, c_lo, c_hi)
    return (max(a - b3 - c, lo), max(a - b2 + c, lo), max(a + b3 - c, lo), max(a + b2 + c, lo))


@nb.njit(cache=True)
def _tilt(ax, ay, gz, psi):
    """Roll and pitch (φ, θ) [rad] that point the thrust along (a_x, a_y, g + a_z) at yaw ψ."""
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    n = math.sqrt(ax * ax + ay * ay + gz * gz)
    return (math.asin(clip((ax * spsi - ay * cpsi) / n, -1.0, 1.0)),
            math.atan2(ax * cpsi + ay * spsi, gz))


#: half-width [s] of the central differences along the feed-forward's jet
_JET_H = 0.01


@nb.njit(inline="always")
def _course_channel(vp, u, chi, chif, improved):
    # the command filter and the course loop: (χ̇_f, χ̇, 1.0 when ω_max is active). Every
    # array entry is read first (in every helper here): an array read only inside a branch
    # keeps a reference count, which this kernel would pay per call
    tau = vp[C_TAU]
    kchi = vp[C_KCHI]
    omax = vp[C_OMAX]
    native = u[U_RATE_NATIVE]
    rate = u[U_RATE]
    chi_d = u[U_CHI_D]
    if native > 0.5:
        # rate-native law (autopilot loiter laws): its turn-rate command drives the virtual
        # course directly, as in the planar course loop; the filter state follows χ
        fdot = wrap_angle(chi - chif) / tau
        raw = rate
    else:
        fdot = wrap_angle(chi_d - chif) / tau
        raw = kchi * wrap_angle(chif - chi)
        if improved:
            fdot += rate
            raw += fdot
    chi_dot = saturate(raw, omax)
    csat = 1.0 if abs(raw) >= omax else 0.0
    return fdot, chi_dot, csat


@nb.njit(inline="always")
def _course_derivatives(vp, s, u, sdot, fdot, chi_dot, csat, improved):
    # χ̈, χ⃛ of the virtual course (improved mode; else 0): χ̈_d, χ⃛_d from three cascaded
    # first-order filters of χ̇_d (lag cancelled to O(τ³), O(τ²)), then through the filter and
    # the course loop; writes the filters' derivatives
    taud = vp[C_TAUD]
    tau = vp[C_TAU]
    kchi = vp[C_KCHI]
    rate = u[U_RATE]
    native = u[U_RATE_NATIVE]
    rf1 = s[S_RF1]
    rf2 = s[S_RF2]
    rf3 = s[S_RF3]
    chidd = 0.0
    chiddd = 0.0
    df1 = 0.0
    df2 = 0.0
    df3 = 0.0
    if improved:
        df1 = (rate - rf1) / taud
        df2 = (df1 - rf2) / taud
        df3 = (df2 - rf3) / taud
        if native < 0.5 and csat == 0.0:
            cdd = df1 + taud * df2 + taud * taud * df3  # χ̈_d
            cddd = df2 + 2.0 * taud * df3  # χ⃛_d
            fdd = cdd + (rate - fdot) / tau  # χ̈_f
            fddd = cddd + (cdd - fdd) / tau  # χ⃛_f
            chidd = fdd + kchi * (fdot - chi_dot)
            chiddd = fddd + kchi * (fdd - chidd)
    sdot[S_RF1] = df1
    sdot[S_RF2] = df2
    sdot[S_RF3] = df3
    return chidd, chiddd


@nb.njit(inline="always")
def _tangential_speed(vp, s, u, cg, sg):
    # the phase-locked tangential speed: (γ̇, ξ̇, V_t, V̇_t)
    gam = u[U_GAMMA]
    dist = u[U_D]
    rr = dist - u[U_E]
    chi_d = u[U_CHI_D]
    vx = s[S_VX]
    vy = s[S_VY]
    xi = s[S_XI]
    v0 = vp[C_V0]
    lock = vp[C_PL]
    kgam = vp[C_KGAM]
    vmin = vp[C_VMIN]
    vmax = vp[C_VMAX]
    sdir = 1.0 if sin_nonnegative(chi_d - gam) else -1.0
    gdot = (cg * vy - sg * vx) / dist
    xidot = gdot - sdir * v0 / rr
    vt = v0
    vtdot = 0.0
    if lock > 0.5:
        vraw = v0 - sdir * kgam * rr * wrap_angle(xi)
        vt = clip(vraw, vmin, vmax)
        if vmin < vraw < vmax:
            vtdot = -sdir * kgam * rr * xidot
    return gdot, xidot, vt, vtdot


@nb.njit(inline="always")
def _velocity_loop(vp, s, u, cg, sg, ct, st, gdot, vt, vtdot, chi_dot, improved):
    # the velocity reference's P loop (with its feed-forward in improved mode and the known
    # wind's drag cancelled), limited to a_max: (a_x, a_y, β = c/m or 0, limited)
    vx = s[S_VX]
    vy = s[S_VY]
    e = u[U_E]
    r1 = u[U_R1]
    krad = vp[C_KRAD]
    kv = vp[C_KV]
    amax = vp[C_AMAX]
    m = vp[P_M]
    comp = vp[vp.size + P_WCOMP]
    cdrag = vp[vp.size + P_CDRAG]
    wx = vp[vp.size + P_WX]
    wy = vp[vp.size + P_WY]
    ax = kv * (vt * ct - krad * e * cg - vx)
    ay = kv * (vt * st - krad * e * sg - vy)
    if improved:
        edot = cg * vx + sg * vy - r1 * gdot  # ė = ḋ − r'(γ) γ̇
        ax += vtdot * ct - vt * chi_dot * st - krad * (edot * cg - e * gdot * sg)
        ay += vtdot * st + vt * chi_dot * ct - krad * (edot * sg + e * gdot * cg)
    # the drag the plant will feel on the air velocity, cancelled with the known wind
    beta = 0.0
    if comp > 0.5 and cdrag > 0.0:
        beta = cdrag / m
        ax += beta * (vx - wx)
        ay += beta * (vy - wy)
    an = norm2(ax, ay)
    limited = an > amax
    if limited:
        ax *= amax / an
        ay *= amax / an
    return ax, ay, beta, limited


@nb.njit(inline="always")
def _thrust_and_tilt(vp, s, ax, ay, cpsi, spsi, limited, improved):
    # acceleration -> thrust U1 and attitude (φ_d, θ_d); improved mode limits the tilt and
    # returns the vertical g + a_z (paper mode: g): (a_x, a_y, g_z, U1, φ_d, θ_d, z_d − z,
    # limited)
    m = vp[P_M]
    g = vp[P_G]
    vz = s[S_VZ]
    zerr = vp[C_ZD] - s[S_Z]
    gz = g
    if improved:
        az = saturate(vp[C_KZ] * zerr - vp[C_KVZ] * vz, vp[C_AZMAX])
        gz = g + az
        hmax = gz * math.tan(min(vp[C_PHIMAX], vp[C_THMAX]))
        h = norm2(ax, ay)
        if h > hmax:
            limited = True
            ax *= hmax / h
            ay *= hmax / h
        u1 = m * math.sqrt(ax * ax + ay * ay + gz * gz)
        phi_d = math.asin(clip(m * (ax * spsi - ay * cpsi) / u1, -1.0, 1.0))
        th_d = math.atan2(ax * cpsi + ay * spsi, gz)
    else:
        th_d = saturate((ax * cpsi + ay * spsi) / g, vp[C_THMAX])
        phi_d = saturate((ax * spsi - ay * cpsi) / g, vp[C_PHIMAX])
        u1 = max(m * (g + vp[C_KZ] * zerr - vp[C_KVZ] * vz), 0.0)
    return ax, ay, gz, u1, phi_d, th_d, zerr, limited


@nb.njit(inline="always")
def _attitude_jet(vp, s, ax, ay, gz, ct, st, vt, chi_dot, chidd, chiddd, beta, psdd, phi_d,
                  th_d):
    # the feed-forward of (φ̈_d, θ̈_d): rates and accelerations of (φ_d, θ_d) along the
    # second-order jet in time of the centripetal feed-forward a + ȧ τ + ä τ²/2 and the yaw
    # ψ + ψ̇ τ + ψ̈ τ²/2 (central differences at τ = ±h, exact to O(h²))
    psi = s[S_PSI]
    r = s[S_R]
    kd_phi = vp[C_KDPHI]
    kd_th = vp[C_KDTH]
    ct2 = chi_dot * chi_dot
    dax = -vt * (chidd * st + ct2 * ct)
    day = vt * (chidd * ct - ct2 * st)
    ddax = vt * (-chiddd * st - 3.0 * chi_dot * chidd * ct + ct2 * chi_dot * st)
    dday = vt * (chiddd * ct - 3.0 * chi_dot * chidd * st - ct2 * chi_dot * ct)
    if beta > 0.0:  # the drag compensation's own derivatives, β v̇ and β v̈
        ddax += beta * dax
        dday += beta * day
        dax += -beta * vt * chi_dot * st
        day += beta * vt * chi_dot * ct
    hj = _JET_H
    hh = 0.5 * hj * hj
    pp, tp = _tilt(ax + hj * dax + hh * ddax, ay + hj * day + hh * dday, gz,
                   psi + hj * r + hh * psdd)
    pm, tm = _tilt(ax - hj * dax + hh * ddax, ay - hj * day + hh * dday, gz,
                   psi - hj * r + hh * psdd)
    # (φ_d, θ_d themselves are the jet's centre, equal to _tilt's to rounding)
    return ((pp - 2.0 * phi_d + pm) / (hj * hj) + kd_phi * (pp - pm) / (2.0 * hj),
            (tp - 2.0 * th_d + tm) / (hj * hj) + kd_th * (tp - tm) / (2.0 * hj))


@nb.njit(inline="always")
def _attitude_loops(vp, s, phi_d, th_d, psi_d, chi_dot, chidd, improved):
    # the attitude PD loops (improved mode: the yaw loop with χ̇ and χ̈ fed forward and its
    # acceleration limited): (φ̈, θ̈, ψ̈) commanded
    phdd = vp[C_KPPHI] * (phi_d - s[S_PHI]) - vp[C_KDPHI] * s[S_P]
    thdd = vp[C_KPTH] * (th_d - s[S_TH]) - vp[C_KDTH] * s[S_Q]
    if improved:
        yaw = vp[C_KPPSI] * wrap_angle(psi_d - s[S_PSI]) + vp[C_KDPSI] * (chi_dot - s[S_R])
        psdd = saturate(yaw + chidd, vp[C_YAWACC])
    else:
        psdd = vp[C_KPPSI] * wrap_angle(psi_d - s[S_PSI]) - vp[C_KDPSI] * s[S_R]
    return phdd, thdd, psdd


@nb.njit(inline="always")
def _rotors(vp, s, u1, phdd, thdd, psdd, improved):
    # moments by model inversion, then the rotor speeds: improved mode compensates the
    # gyroscopic moment once and mixes with priorities; paper mode commands the unconstrained
    # allocation (the plant clips it). Returns (act, the allocation's Ω² min and max)
    ix = vp[P_IX]
    iy = vp[P_IY]
    iz = vp[P_IZ]
    arm = vp[P_L]
    jr = vp[P_JR]
    p = s[S_P]
    q = s[S_Q]
    r = s[S_R]
    u2 = ix / arm * (phdd - q * r * (iy - iz) / ix)
    u3 = iy / arm * (thdd - p * r * (iz - ix) / iy)
    u4 = iz * (psdd - p * q * (ix - iy) / iz)
    q1, q2, q3, q4 = allocate(vp, u1, u2, u3, u4)
    if improved:
        # one-pass gyroscopic compensation with the speeds this command would need
        m1, m2, m3, m4 = _priority_mix(vp, u1, u2, u3, u4)
        om_hat = residual_speed(math.sqrt(m1), math.sqrt(m2), math.sqrt(m3), math.sqrt(m4))
        u2 += jr / arm * q * om_hat
        u3 -= jr / arm * p * om_hat
        q1, q2, q3, q4 = allocate(vp, u1, u2, u3, u4)
        m1, m2, m3, m4 = _priority_mix(vp, u1, u2, u3, u4)
        act = (u1, u2, u3, u4, math.sqrt(m1), math.sqrt(m2), math.sqrt(m3), math.sqrt(m4))
    else:
        act = (u1, u2, u3, u4, _ssqrt(q1), _ssqrt(q2), _ssqrt(q3), _ssqrt(q4))
    return act, min(min(q1, q2), min(q3, q4)), max(max(q1, q2), max(q3, q4))


@nb.njit(cache=True)
def os4_controller(vp, t, s, u, sdot, aux):
    """Controller kernel of the OS4 (the cascade of the module docstring).

    Parameters
    ----------
    vp : ndarray
        Packed OS4 parameters (:meth:`OS4.params`: plant block, then the ``C_*`` block).
    t : float
        Time [s] (unused: the cascade is time-invariant).
    s : ndarray
        Vehicle state (layout in :mod:`glass_guidance.vehicles.os4_model`); only read.
    u : ndarray
        Guidance input (:data:`~glass_guidance.vehicles.base.U_LEN` entries).
    sdot : ndarray
        Output: the derivatives of the controller's states (``chi``, ``chi_f``, ``xi``,
        ``rate_f1..3``).
    aux : ndarray
        Output: the controller's block of the auxiliary outputs (:data:`CONTROL_AUX_NAMES`).

    Returns
    -------
    turn_rate : float
        Virtual course rate χ̇ [rad/s].
    flag : float
        1.0 when its limit ω_max is active, else 0.0.
    act : tuple of 8 floats
        Actuator command ``(U1, U2, U3, U4, Omega_1..Omega_4)`` [N, N, N, N m, rad/s]
        (:mod:`glass_guidance.vehicles.os4_model`).
    """
    improved = vp[C_MODE] > 0.5
    chi = s[S_CHI]
    psi = s[S_PSI]
    fdot, chi_dot, csat = _course_channel(vp, u, chi, s[S_CHIF], improved)
    chidd, chiddd = _course_derivatives(vp, s, u, sdot, fdot, chi_dot, csat, improved)
    cg = math.cos(u[U_GAMMA])
    sg = math.sin(u[U_GAMMA])
    gdot, xidot, vt, vtdot = _tangential_speed(vp, s, u, cg, sg)
    ct = math.cos(chi)
    st = math.sin(chi)
    ax, ay, beta, limited = _velocity_loop(vp, s, u, cg, sg, ct, st, gdot, vt, vtdot, chi_dot,
                                           improved)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    ax, ay, gz, u1, phi_d, th_d, zerr, limited = _thrust_and_tilt(vp, s, ax, ay, cpsi, spsi,
                                                                  limited, improved)
    psi_d = chi
    phdd, thdd, psdd = _attitude_loops(vp, s, phi_d, th_d, psi_d, chi_dot, chidd, improved)
    if improved and not limited:
        jet_phi, jet_th = _attitude_jet(vp, s, ax, ay, gz, ct, st, vt, chi_dot, chidd, chiddd,
                                        beta, psdd, phi_d, th_d)
        phdd += jet_phi
        thdd += jet_th
    act, qmin, qmax = _rotors(vp, s, u1, phdd, thdd, psdd, improved)
    sdot[S_CHI] = chi_dot
    sdot[S_CHIF] = fdot
    sdot[S_XI] = xidot
    aux[A_PHID] = phi_d
    aux[A_THD] = th_d
    aux[A_PSID] = psi_d
    aux[A_TILTC] = max(abs(phi_d), abs(th_d))
    aux[A_WCMIN] = _ssqrt(qmin)
    aux[A_WCMAX] = _ssqrt(qmax)
    aux[A_RSAT] = 1.0 if (qmin < vp[P_WMIN] * vp[P_WMIN] or qmax > vp[P_WMAX] * vp[P_WMAX]) \
        else 0.0
    aux[A_ZERR] = -zerr
    return chi_dot, csat, act
