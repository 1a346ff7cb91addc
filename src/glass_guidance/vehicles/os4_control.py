"""OS4 autopilot cascade: course command -> velocity -> acceleration -> attitude -> rotors.

The cascade is vehicle-level control: it takes the guidance input ``u`` (course command
``u[0]`` and its rate ``u[1]``, standoff error ``u[3]``, LOS angle ``u[4]``, range ``u[5]``) and
never calls the law. Two modes share the plant (:mod:`glass_guidance.vehicles.os4_model`):

``paper`` (mode 0) — the GLASS authors' script (baselines.md §6.1, errata item 6):
  filtered command χ̇_f = wrap(χ_d − χ_f)/τ; χ̇ = sat(k_χ wrap(χ_f − χ), ω_max);
  v_ref = V_t t̂(χ) − k_rad e r̂(γ) with the phase-locked schedule
  V_t = sat(V0 − s k_γ r wrap(ξ), V_min, V_max), ξ̇ = γ̇ − s V0/r (so wrap(ξ) = wrap(γ − γ_ref),
  γ_ref = γ0 + s (V0/r) t); a = k_v (v_ref − v), |a| ≤ a_max; small-angle tilt inversion
  θ_d = (a_x cψ + a_y sψ)/g, φ_d = (a_x sψ − a_y cψ)/g, clipped; ψ_d = χ;
  U1 = max(m (g + k_z (z_d − z) − k_vz ż), 0); attitude PD with model inversion (Ω̂ = 0).

``improved`` (mode 1) — the same structure with the steady-state biases removed:
  rate feed-forward in the filter and the course loop (χ̇_f = χ̇_d + wrap(χ_d − χ_f)/τ,
  χ̇ = sat(χ̇_f + k_χ wrap(χ_f − χ), ω_max)); acceleration feed-forward a_ff = dv_ref/dt
  (centripetal V_t χ̇ n̂(χ), speed-schedule and radial-correction terms, with ė = r̂·v, exact for
  circles); vertical acceleration a_z = sat(k_z (z_d − z) − k_vz ż, a_z,max); the horizontal
  acceleration is limited so the thrust tilt stays within the tilt limit; exact thrust/tilt
  inversion U1 = m |a + g ẑ|, φ_d = asin(m (a_x sψ − a_y cψ)/U1),
  θ_d = atan((a_x cψ + a_y sψ)/(g + a_z));
  yaw PD with χ̇ feed-forward and a yaw-acceleration limit; gyroscopic compensation with the
  allocated rotor speeds; a prioritising mixer (roll/pitch, then thrust, then yaw) that keeps
  every rotor inside [Ω_min, Ω_max].

The direction s is read from the command: for GLASS sin(χ_d − γ) has the sign of s.

Rotor limits: ``rotor_limits = 0`` ("ideal-commands") applies the commanded U1..U4 to the body,
as the authors' script does; ``1`` ("saturated") applies the forces of the saturated rotor
speeds. The gyroscopic term always uses the (saturated) rotor speeds.
"""

from __future__ import annotations

import math

import numba as nb

from glass_guidance.core.angles import saturate, wrap_angle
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
    N_PLANT_PARAMS,
    P_B,
    P_D,
    P_G,
    P_IX,
    P_IY,
    P_IZ,
    P_JR,
    P_L,
    P_M,
    P_WMAX,
    P_WMIN,
    S_CHI,
    S_CHIF,
    S_P,
    S_PHI,
    S_PSI,
    S_Q,
    S_R,
    S_TH,
    S_VX,
    S_VY,
    S_VZ,
    S_XI,
    S_Z,
    allocate,
    plant_rhs,
    residual_speed,
    rotor_forces,
)

# control parameter indices (after the plant block)
(C_ZD, C_KCHI, C_OMAX, C_TAU, C_V0, C_KV, C_AMAX, C_KRAD, C_PHIMAX, C_THMAX, C_PL, C_KGAM,
 C_VMIN, C_VMAX, C_KZ, C_KVZ, C_KPPHI, C_KDPHI, C_KPTH, C_KDTH, C_KPPSI, C_KDPSI, C_MODE,
 C_ROTOR, C_AZMAX, C_YAWACC) = range(N_PLANT_PARAMS, N_PLANT_PARAMS + 26)
N_PARAMS = N_PLANT_PARAMS + 26

AUX_NAMES = ("phi_cmd", "theta_cmd", "psi_cmd", "tilt", "tilt_cmd", "omega_1", "omega_2",
             "omega_3", "omega_4", "omega_cmd_min", "omega_cmd_max", "rotor_saturated",
             "altitude_error", "U1", "U2", "U3", "U4")
(A_PHID, A_THD, A_PSID, A_TILT, A_TILTC, A_W1, A_W2, A_W3, A_W4, A_WCMIN, A_WCMAX, A_RSAT,
 A_ZERR, A_U1, A_U2, A_U3, A_U4) = range(len(AUX_NAMES))


@nb.njit(cache=True)
def _ssqrt(q):
    """Signed square root: the 'rotor speed' of a requested Ω² (negative if Ω² < 0)."""
    return math.sqrt(q) if q >= 0.0 else -math.sqrt(-q)


@nb.njit(cache=True)
def _clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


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
    a = _clip(a, lo + bm, hi - bm)
    c_lo = max(a + abs(b3) - hi, lo - a + abs(b2))
    c_hi = min(a - abs(b3) - lo, hi - a - abs(b2))
    c = _clip(c, c_lo, c_hi)
    return (max(a - b3 - c, lo), max(a - b2 + c, lo), max(a + b3 - c, lo), max(a + b2 + c, lo))


@nb.njit(cache=True)
def os4_rhs(vp, t, s, u, sdot, aux):
    """Vehicle ``rhs`` kernel of the OS4 quadrotor (plant + cascade); see the module docstring.

    Returns the virtual course rate χ̇ [rad/s] and 1.0 when its limit ω_max is active.
    """
    m = vp[P_M]
    g = vp[P_G]
    ix = vp[P_IX]
    iy = vp[P_IY]
    iz = vp[P_IZ]
    arm = vp[P_L]
    jr = vp[P_JR]
    wmax2 = vp[P_WMAX] * vp[P_WMAX]
    wmin2 = vp[P_WMIN] * vp[P_WMIN]
    improved = vp[C_MODE] > 0.5
    chi_d = u[U_CHI_D]
    e = u[U_E]
    gam = u[U_GAMMA]
    dist = u[U_D]
    vx = s[S_VX]
    vy = s[S_VY]
    vz = s[S_VZ]
    chi = s[S_CHI]
    chif = s[S_CHIF]
    psi = s[S_PSI]
    phi = s[S_PHI]
    th = s[S_TH]
    p = s[S_P]
    q = s[S_Q]
    r = s[S_R]

    # --- course channel -------------------------------------------------------------------
    if u[U_RATE_NATIVE] > 0.5:
        # rate-native law (autopilot loiter laws): its turn-rate command drives the virtual
        # course directly, as in the planar course loop; the filter state follows χ
        fdot = wrap_angle(chi - chif) / vp[C_TAU]
        raw = u[U_RATE]
    else:
        fdot = wrap_angle(chi_d - chif) / vp[C_TAU]
        raw = vp[C_KCHI] * wrap_angle(chif - chi)
        if improved:
            fdot += u[U_RATE]
            raw += fdot
    omax = vp[C_OMAX]
    chi_dot = saturate(raw, omax)
    csat = 1.0 if abs(raw) >= omax else 0.0

    # --- phase-locked tangential speed ------------------------------------------------------
    cg = math.cos(gam)
    sg = math.sin(gam)
    rr = dist - e
    sdir = 1.0 if math.sin(chi_d - gam) >= 0.0 else -1.0
    gdot = (cg * vy - sg * vx) / dist
    v0 = vp[C_V0]
    xidot = gdot - sdir * v0 / rr
    vt = v0
    vtdot = 0.0
    if vp[C_PL] > 0.5:
        vraw = v0 - sdir * vp[C_KGAM] * rr * wrap_angle(s[S_XI])
        vt = _clip(vraw, vp[C_VMIN], vp[C_VMAX])
        if vp[C_VMIN] < vraw < vp[C_VMAX]:
            vtdot = -sdir * vp[C_KGAM] * rr * xidot

    # --- velocity reference and P loop ------------------------------------------------------
    ct = math.cos(chi)
    st = math.sin(chi)
    krad = vp[C_KRAD]
    kv = vp[C_KV]
    ax = kv * (vt * ct - krad * e * cg - vx)
    ay = kv * (vt * st - krad * e * sg - vy)
    if improved:
        edot = cg * vx + sg * vy - u[U_R1] * gdot  # ė = ḋ − r'(γ) γ̇
        ax += vtdot * ct - vt * chi_dot * st - krad * (edot * cg - e * gdot * sg)
        ay += vtdot * st + vt * chi_dot * ct - krad * (edot * sg + e * gdot * cg)
    an = math.hypot(ax, ay)
    amax = vp[C_AMAX]
    if an > amax:
        ax *= amax / an
        ay *= amax / an

    # --- acceleration -> attitude and thrust --------------------------------------------------
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    zerr = vp[C_ZD] - s[S_Z]
    if improved:
        az = saturate(vp[C_KZ] * zerr - vp[C_KVZ] * vz, vp[C_AZMAX])
        gz = g + az
        hmax = gz * math.tan(min(vp[C_PHIMAX], vp[C_THMAX]))
        h = math.hypot(ax, ay)
        if h > hmax:
            ax *= hmax / h
            ay *= hmax / h
        u1 = m * math.sqrt(ax * ax + ay * ay + gz * gz)
        phi_d = math.asin(_clip(m * (ax * spsi - ay * cpsi) / u1, -1.0, 1.0))
        th_d = math.atan2(ax * cpsi + ay * spsi, gz)
    else:
        th_d = saturate((ax * cpsi + ay * spsi) / g, vp[C_THMAX])
        phi_d = saturate((ax * spsi - ay * cpsi) / g, vp[C_PHIMAX])
        u1 = max(m * (g + vp[C_KZ] * zerr - vp[C_KVZ] * vz), 0.0)
    psi_d = chi

    # --- attitude loops -------------------------------------------------------------------
    phdd = vp[C_KPPHI] * (phi_d - phi) - vp[C_KDPHI] * p
    thdd = vp[C_KPTH] * (th_d - th) - vp[C_KDTH] * q
    if improved:
        psdd = saturate(vp[C_KPPSI] * wrap_angle(psi_d - psi) + vp[C_KDPSI] * (chi_dot - r),
                        vp[C_YAWACC])
    else:
        psdd = vp[C_KPPSI] * wrap_angle(psi_d - psi) - vp[C_KDPSI] * r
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
    else:
        m1 = _clip(q1, wmin2, wmax2)
        m2 = _clip(q2, wmin2, wmax2)
        m3 = _clip(q3, wmin2, wmax2)
        m4 = _clip(q4, wmin2, wmax2)
    qmin = min(min(q1, q2), min(q3, q4))
    qmax = max(max(q1, q2), max(q3, q4))
    rsat = 1.0 if (qmin < wmin2 or qmax > wmax2) else 0.0
    w1 = math.sqrt(m1)
    w2 = math.sqrt(m2)
    w3 = math.sqrt(m3)
    w4 = math.sqrt(m4)
    if vp[C_ROTOR] > 0.5:
        u1, u2, u3, u4 = rotor_forces(vp, w1, w2, w3, w4)
    plant_rhs(vp, s, u1, u2, u3, u4, residual_speed(w1, w2, w3, w4), sdot)
    sdot[S_CHI] = chi_dot
    sdot[S_CHIF] = fdot
    sdot[S_XI] = xidot

    aux[A_PHID] = phi_d
    aux[A_THD] = th_d
    aux[A_PSID] = psi_d
    aux[A_TILT] = max(abs(phi), abs(th))
    aux[A_TILTC] = max(abs(phi_d), abs(th_d))
    aux[A_W1] = w1
    aux[A_W2] = w2
    aux[A_W3] = w3
    aux[A_W4] = w4
    aux[A_WCMIN] = _ssqrt(qmin)
    aux[A_WCMAX] = _ssqrt(qmax)
    aux[A_RSAT] = rsat
    aux[A_ZERR] = -zerr
    aux[A_U1] = u1
    aux[A_U2] = u2
    aux[A_U3] = u3
    aux[A_U4] = u4
    if abs(phi) >= 0.5 * math.pi or abs(th) >= 0.5 * math.pi:
        return chi_dot, -1.0  # turned over: tell the simulator the flight is lost
    return chi_dot, csat
