"""OS4 quadrotor plant (Bouabdallah 2004 form, as in baselines.md §6): compiled kernels.

State layout (15 entries, SI units, radians, z up)::

    s = [x, y, z, vx, vy, vz, phi, theta, psi, p, q, r, chi, chi_f, xi]

``p, q, r`` are the Euler-angle rates φ̇, θ̇, ψ̇, used in place of body rates as in Bouabdallah's
model. ``chi`` (virtual course), ``chi_f`` (filtered course command) and ``xi`` (integrated phase
error of the phase-locked speed schedule) belong to the autopilot cascade
(:mod:`glass_guidance.vehicles.os4_control`).

Equations of motion::

    φ̈ = θ̇ψ̇ (I_y − I_z)/I_x − (J_r/I_x) θ̇ Ω_r + (l/I_x) U2
    θ̈ = φ̇ψ̇ (I_z − I_x)/I_y + (J_r/I_y) φ̇ Ω_r + (l/I_y) U3
    ψ̈ = φ̇θ̇ (I_x − I_y)/I_z + U4/I_z
    ẍ = (cφ sθ cψ + sφ sψ) U1/m,  ÿ = (cφ sθ sψ − sφ cψ) U1/m,  z̈ = −g + cφ cθ U1/m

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
which is inconsistent; baselines.md §6 and the EPFL thesis simulator use the convention here.)
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# --- packed physical parameters (first block of the OS4 parameter vector) -------------------
P_M, P_IX, P_IY, P_IZ, P_L, P_B, P_D, P_JR, P_G, P_WMIN, P_WMAX = range(11)
N_PLANT_PARAMS = 11

# --- state indices -------------------------------------------------------------------------
S_X, S_Y, S_Z, S_VX, S_VY, S_VZ, S_PHI, S_TH, S_PSI, S_P, S_Q, S_R, S_CHI, S_CHIF, S_XI = range(15)
N_STATE = 15
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r",
               "chi", "chi_f", "xi")

__all__ = ["plant_rhs", "rotor_forces", "allocate", "residual_speed", "rotor_plant_rhs",
           "STATE_NAMES", "N_STATE"]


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


def hover_speed(vp: np.ndarray) -> float:
    """Rotor speed √(m g / 4b) [rad/s] at which the four rotors carry the weight."""
    return math.sqrt(vp[P_M] * vp[P_G] / (4.0 * vp[P_B]))
