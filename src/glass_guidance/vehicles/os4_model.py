"""OS4 quadrotor plant (Bouabdallah 2004 form): compiled kernels.

The plant is everything physical: the rotor limit model and the rigid body. It is driven by the
actuator command of a controller (:mod:`glass_guidance.vehicles.os4_control`) and never reads the
guidance input; :mod:`glass_guidance.sim.compose` joins the two into the vehicle's right-hand side.

State layout (18 entries, SI units, radians, z up)::

    s = [x, y, z, vx, vy, vz, phi, theta, psi, p, q, r,
         chi, chi_f, xi, rate_f1, rate_f2, rate_f3]

Entries 0..11 belong to the plant (written by :func:`os4_plant`). ``p, q, r`` are the
Euler-angle rates φ̇, θ̇, ψ̇, used in place of body rates as in Bouabdallah's model. Entries
12..17 belong to the controller (written by the controller kernel): ``chi`` (virtual course),
``chi_f`` (filtered course command), ``xi`` (integrated phase error of the phase-locked speed
schedule) and ``rate_f1..3`` (a cascade of three first-order filters of the course command's
rate [rad/s], from which the improved cascade estimates the rate's derivatives; at rest in
paper mode).

Actuator command (what a controller hands the plant, a tuple of 8 floats)::

    act = (U1, U2, U3, U4, Omega_1, Omega_2, Omega_3, Omega_4)

``U1..U4`` are the commanded thrust [N], roll/pitch moment factors [N] (multiplied by l in the
dynamics) and yaw torque [N m]; ``Omega_i`` the commanded rotor speeds [rad/s], which may lie
outside [Ω_min, Ω_max] (a negative value is the signed square root of a negative Ω²).

Rotor limit model (:data:`P_ROTOR`): the realised rotor speeds are the commands clipped to
[Ω_min, Ω_max]. With ``rotor_limits = 1`` ("saturated") the body feels the forces of the
realised speeds; with ``0`` ("ideal-commands", the GLASS authors' script) it feels the commanded
U1..U4 exactly. The gyroscopic term always uses the realised speeds.

Equations of motion::

    φ̈ = θ̇ψ̇ (I_y − I_z)/I_x − (J_r/I_x) θ̇ Ω_r + (l/I_x) U2
    θ̈ = φ̇ψ̇ (I_z − I_x)/I_y + (J_r/I_y) φ̇ Ω_r + (l/I_y) U3
    ψ̈ = φ̇θ̇ (I_x − I_y)/I_z + U4/I_z
    ẍ = (cφ sθ cψ + sφ sψ) U1/m,  ÿ = (cφ sθ sψ − sφ cψ) U1/m,  z̈ = −g + cφ cθ U1/m

Wind (:data:`WIND_PARAM_NAMES`, the last block of the packed vector): a linear drag force on
the velocity relative to the air, with a constant horizontal wind w = (w_x, w_y) [m/s]::

    ẍ += −(c/m)(ẋ − w_x),   ÿ += −(c/m)(ẏ − w_y),   z̈ += −(c/m) ż

c [N s/m] is the linear drag coefficient (``linear_drag``; 0, the default, is the paper's
drag-free model and the wind then has no effect). A linear drag of this kind is what rotor
drag (blade flapping and induced drag) gives a multirotor at low speed; mass-normalised
coefficients c/m of a few tenths per second are the order reported for small quadrotors, and
``examples/os4_small_quad_wind.toml`` assumes c/m = 0.3 1/s (c = 0.072 N s/m for m = 0.24 kg).

Rotor forces (thrust factor b, drag factor d)::

    U1 = b ΣΩ_i²,  U2 = b (Ω4² − Ω2²),  U3 = b (Ω3² − Ω1²),  U4 = d (Ω2² + Ω4² − Ω1² − Ω3²)

**Sign convention (one, physically consistent).** Rotors 1 and 3 spin counter-clockwise seen
from above (angular velocity +Ω ẑ_body), rotors 2 and 4 clockwise. A rotor's drag reaction on
the body is opposite to its spin, so rotors 2 and 4 push the body CCW: the yaw torque is
+U4 with the U4 above (the usual formula). The rotors' net angular momentum is
h = J_r Ω_r ẑ_body with

    Ω_r = Ω1 − Ω2 + Ω3 − Ω4,

and the gyroscopic torque −ω × h = (−J_r q Ω_r, +J_r p Ω_r, 0) gives the ∓ signs above. (The
GLASS authors' script, like many reproductions, pairs the same U4 with Ω_r = Ω2 + Ω4 − Ω1 − Ω3,
which is inconsistent; Bouabdallah's EPFL thesis simulator uses the convention here.)
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# --- packed physical parameters (first block of the OS4 parameter vector) -------------------
#: mass, inertias, arm, thrust and drag factors, rotor inertia, gravity, rotor speed range, and
#: the rotor limit model (1.0: the body feels the saturated rotors; 0.0: the commanded U1..U4)
PLANT_PARAM_NAMES = ("mass", "ixx", "iyy", "izz", "arm", "thrust_factor", "drag_factor",
                     "rotor_inertia", "gravity", "omega_min", "omega_max", "rotor_saturated")
P_M, P_IX, P_IY, P_IZ, P_L, P_B, P_D, P_JR, P_G, P_WMIN, P_WMAX, P_ROTOR = range(12)
N_PLANT_PARAMS = len(PLANT_PARAM_NAMES)
#: the wind block, the LAST entries of the packed vector (after the controller's): linear drag
#: c [N s/m], wind (w_x, w_y) [m/s], and 1.0 when the controller compensates the drag
WIND_PARAM_NAMES = ("linear_drag", "wind_x", "wind_y", "wind_compensation")
#: their indices counted from the end of the packed vector
P_CDRAG, P_WX, P_WY, P_WCOMP = -4, -3, -2, -1

# --- state indices -------------------------------------------------------------------------
(S_X, S_Y, S_Z, S_VX, S_VY, S_VZ, S_PHI, S_TH, S_PSI, S_P, S_Q, S_R, S_CHI, S_CHIF, S_XI,
 S_RF1, S_RF2, S_RF3) = range(18)
N_STATE = 18
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r",
               "chi", "chi_f", "xi", "rate_f1", "rate_f2", "rate_f3")
#: number of leading state entries that belong to the plant (the rest are the controller's)
N_PLANT_STATE = 12

# --- actuator command (the plant's input) --------------------------------------------------
ACT_U1, ACT_U2, ACT_U3, ACT_U4, ACT_W1, ACT_W2, ACT_W3, ACT_W4 = range(8)
N_ACT = 8

# --- auxiliary outputs written by the plant (the first block of the OS4's aux vector) -------
#: largest |roll| or |pitch| [rad], realised rotor speeds [rad/s], applied U1..U4
PLANT_AUX_NAMES = ("tilt", "omega_1", "omega_2", "omega_3", "omega_4", "U1", "U2", "U3", "U4")
A_TILT, A_W1, A_W2, A_W3, A_W4, A_U1, A_U2, A_U3, A_U4 = range(9)
N_PLANT_AUX = 9

__all__ = ["os4_plant", "plant_rhs", "rotor_forces", "allocate", "residual_speed",
           "rotor_plant_rhs", "clip", "STATE_NAMES", "N_STATE", "N_PLANT_STATE", "N_ACT",
           "PLANT_AUX_NAMES", "PLANT_PARAM_NAMES", "WIND_PARAM_NAMES"]


@nb.njit(cache=True)
def clip(v, lo, hi):
    """``v`` clipped to [lo, hi] (NaN stays NaN)."""
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@nb.njit(cache=True)
def rotor_forces(vp, w1, w2, w3, w4):
    """Thrust U1 [N] and moments U2, U3 [N] (times l in the dynamics), U4 [N m] from rotor speeds.

    ``w1..w4`` are rotor speeds [rad/s]; see the module docstring for the numbering.
    """
    b = vp[P_B]
    d = vp[P_D]
    q1 = w1 * w1
    q2 = w2 * w2
    q3 = w3 * w3
    q4 = w4 * w4
    return b * (q1 + q2 + q3 + q4), b * (q4 - q2), b * (q3 - q1), d * (q2 + q4 - q1 - q3)


@nb.njit(cache=True)
def residual_speed(w1, w2, w3, w4):
    """Net rotor speed Ω_r = Ω1 − Ω2 + Ω3 − Ω4 [rad/s] along +z_body (module convention)."""
    return w1 - w2 + w3 - w4


@nb.njit(cache=True)
def allocate(vp, u1, u2, u3, u4):
    """Unconstrained inverse allocation: squared rotor speeds Ω_i² [rad²/s²] for U1..U4.

    May return negative values or values above Ω_max²; saturation is the caller's choice.
    """
    b = vp[P_B]
    d = vp[P_D]
    a = u1 / (4.0 * b)
    c = u4 / (4.0 * d)
    return (a - u3 / (2.0 * b) - c, a - u2 / (2.0 * b) + c,
            a + u3 / (2.0 * b) - c, a + u2 / (2.0 * b) + c)


@nb.njit(cache=True)
def plant_rhs(vp, s, u1, u2, u3, u4, omega_r, sdot):
    """Rigid-body derivatives of the first 12 states for applied U1..U4 and net rotor speed.

    Parameters
    ----------
    vp : ndarray
        Packed parameters (plant block first, see ``P_*``).
    s : ndarray
        State vector (layout in the module docstring).
    u1, u2, u3, u4 : float
        Applied thrust [N], roll/pitch moment factors [N] (multiplied by l), yaw torque [N m].
    omega_r : float
        Net rotor speed Ω_r [rad/s] for the gyroscopic term.
    sdot : ndarray
        Output; entries 0..11 are written.
    """
    m = vp[P_M]
    ix = vp[P_IX]
    iy = vp[P_IY]
    iz = vp[P_IZ]
    arm = vp[P_L]
    jr = vp[P_JR]
    g = vp[P_G]
    phi = s[S_PHI]
    th = s[S_TH]
    psi = s[S_PSI]
    p = s[S_P]
    q = s[S_Q]
    r = s[S_R]
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cth = math.cos(th)
    sth = math.sin(th)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    f = u1 / m
    sdot[S_X] = s[S_VX]
    sdot[S_Y] = s[S_VY]
    sdot[S_Z] = s[S_VZ]
    sdot[S_VX] = (cphi * sth * cpsi + sphi * spsi) * f
    sdot[S_VY] = (cphi * sth * spsi - sphi * cpsi) * f
    sdot[S_VZ] = -g + cphi * cth * f
    if vp.size > N_PLANT_PARAMS and vp[vp.size + P_CDRAG] > 0.0:  # drag on the air velocity
        beta = vp[vp.size + P_CDRAG] / m
        sdot[S_VX] -= beta * (s[S_VX] - vp[vp.size + P_WX])
        sdot[S_VY] -= beta * (s[S_VY] - vp[vp.size + P_WY])
        sdot[S_VZ] -= beta * s[S_VZ]
    sdot[S_PHI] = p
    sdot[S_TH] = q
    sdot[S_PSI] = r
    sdot[S_P] = q * r * (iy - iz) / ix - jr / ix * q * omega_r + arm / ix * u2
    sdot[S_Q] = p * r * (iz - ix) / iy + jr / iy * p * omega_r + arm / iy * u3
    sdot[S_R] = p * q * (ix - iy) / iz + u4 / iz


@nb.njit(cache=True)
def rotor_plant_rhs(vp, s, w1, w2, w3, w4, sdot):
    """Rigid-body derivatives driven directly by rotor speeds ``w1..w4`` [rad/s] (no control)."""
    u1, u2, u3, u4 = rotor_forces(vp, w1, w2, w3, w4)
    plant_rhs(vp, s, u1, u2, u3, u4, residual_speed(w1, w2, w3, w4), sdot)


@nb.njit(cache=True)
def os4_plant(vp, t, s, act, sdot, aux):
    """Plant kernel of the OS4: rotor limit model + rigid body, driven by an actuator command.

    Parameters
    ----------
    vp : ndarray
        Packed parameters (plant block first, see ``P_*``).
    t : float
        Time [s] (unused: the plant is time-invariant).
    s : ndarray
        State vector (layout in the module docstring).
    act : tuple of 8 floats
        Actuator command ``(U1, U2, U3, U4, Omega_1..Omega_4)`` (module docstring).
    sdot : ndarray
        Output; the plant's entries 0..11 are written.
    aux : ndarray
        Output; the plant's block (:data:`PLANT_AUX_NAMES`) is written.

    Returns
    -------
    float
        −1.0 when the body has turned over (|φ| or |θ| ≥ π/2: the flight is lost), else 0.0.
    """
    u1, u2, u3, u4, c1, c2, c3, c4 = act
    wmin = vp[P_WMIN]
    wmax = vp[P_WMAX]
    w1 = clip(c1, wmin, wmax)
    w2 = clip(c2, wmin, wmax)
    w3 = clip(c3, wmin, wmax)
    w4 = clip(c4, wmin, wmax)
    if vp[P_ROTOR] > 0.5:
        u1, u2, u3, u4 = rotor_forces(vp, w1, w2, w3, w4)
    plant_rhs(vp, s, u1, u2, u3, u4, residual_speed(w1, w2, w3, w4), sdot)
    phi = s[S_PHI]
    th = s[S_TH]
    aux[A_TILT] = max(abs(phi), abs(th))
    aux[A_W1] = w1
    aux[A_W2] = w2
    aux[A_W3] = w3
    aux[A_W4] = w4
    aux[A_U1] = u1
    aux[A_U2] = u2
    aux[A_U3] = u3
    aux[A_U4] = u4
    if abs(phi) >= 0.5 * math.pi or abs(th) >= 0.5 * math.pi:
        return -1.0
    return 0.0


def hover_speed(vp: np.ndarray) -> float:
    """Rotor speed √(m g / 4b) [rad/s] at which the four rotors carry the weight."""
    return math.sqrt(vp[P_M] * vp[P_G] / (4.0 * vp[P_B]))
