"""Published reference values (paper and errata) and the paper's simulation setup.

Everything in this module is *input*: either a parameter of the paper's set-up, or a number printed
in the paper (``PAPER_*``) or on the errata page ``docs/errata.md`` (``ERRATA_*``, "authors'
code" = the authors' MATLAB scripts run in GNU Octave). The reproduction never copies these into
its own results; it only prints them beside the values it computes, with the difference.
"""

from __future__ import annotations

# ---------------------------------------------------------------- paper set-up (inputs)
SPEED = 20.0  #: V_g [m/s]
R_D = 200.0  #: standoff circle radius r_d [m]
TUBE = 0.05  #: ε of the paper's text [m]
START_OUTSIDE = (450.0, -250.0)  #: Table 1 outside start [m]
START_INSIDE = (45.0, -25.0)  #: Table 1 inside start [m]
START_INSIDE_TABLE3 = (50.0, -25.0)  #: Table 3 inside start [m] (errata item 4)
GAINS_TABLE2 = (0.02, 0.04, 0.06, 0.08, 0.10)  #: k_G values of Table 2 [1/m]
T_FINAL_IDEAL = 40.0  #: simulated time, ideal runs [s]

K_CHI = 50.0  #: course-loop gain k_χ [1/s]
OMEGA_MAX = 0.5  #: turn-rate limit ω_max [rad/s]
K_TABLE3 = 0.02  #: k_G of Table 3 [1/m]
TUBE_TABLE3 = 0.5  #: ε the authors' Table 3 actually uses [m] (errata item 2)
T_FINAL_TABLE3 = 120.0  #: the authors' script integrates 120 s (errata item 5)

D0_COMPARE = 650.0  #: comparative study initial range [m]
K_COMPARE = 0.007  #: comparative study k_G [1/m]
TUBES_COMPARE = (0.05, 0.5)  #: tubes of the comparative study [m]
T_FINAL_COMPARE = 120.0

# ---------------------------------------------------------------- published values (references)
#: Table 1 as printed (d0, e0 [m], γ0 [deg]); "314.78°" is a typo for 314.78 m (errata item 4).
PAPER_TABLE1 = {
    "outside": {"x0_m": 450.0, "y0_m": -250.0, "d0_m": 514.78, "e0_m": 314.78,
                "gamma0_deg": -29.05},
    "inside": {"x0_m": 45.0, "y0_m": -25.0, "d0_m": 51.48, "e0_m": -148.52,
               "gamma0_deg": -29.05},
}

#: Table 2 (paper = errata), tube-entry times [s]: k_G -> (inside, outside).
PAPER_TABLE2 = {
    0.02: (22.956, 31.276),
    0.04: (14.328, 22.641),
    0.06: (11.689, 20.002),
    0.08: (10.444, 18.757),
    0.10: (9.729, 18.042),
}

#: Table 3 rows: (case, x0, y0, χ0 [deg], paper λ0 [deg], paper T_ana, paper T_sim,
#: errata authors'-code T_sim with the crossing interpolated) — times in s.
PAPER_TABLE3 = (
    ("outside", 450.0, -250.0, 150.73, 179.79, 25.519, 25.978, 25.969),
    ("outside", 450.0, -250.0, -119.27, -90.21, 25.519, 26.363, 27.186),
    ("outside", 450.0, -250.0, 90.73, 119.79, 25.519, 27.199, 26.356),
    ("inside", 50.0, -25.0, -20.15, 6.41, 16.977, 16.442, 16.431),
    ("inside", 50.0, -25.0, 69.85, 96.41, 16.977, 17.287, 17.272),
    ("inside", 50.0, -25.0, -80.15, -53.59, 16.977, 16.598, 16.596),
)
#: Errata item 2: analytic Table 3 times with the text's ε = 0.05 m [s].
ERRATA_TABLE3_TANA_EPS005 = {"outside": 31.276, "inside": 22.734}
#: Errata item 5: steady course-loop bias, first-order estimate and authors' code at 120 s [m].
ERRATA_BIAS_ESTIMATE = 0.0999
ERRATA_BIAS_AUTHORS = 0.09995

#: Comparative study: matched arcsine gain (paper prints −1.439; errata −1.43915), and the
#: tube-entry times [s] (errata; ideal kinematics): ε -> (GLASS, arcsine).
PAPER_K_D = -1.439
ERRATA_K_D = -1.43915
PAPER_TANH_SHAPING = 0.9963  #: tanh(k_G (d0 − r_d)) = tanh(3.15) as printed
PAPER_E0D = -9.0 / 13.0  #: e_{0,D} as printed (−9/13)
ERRATA_COMPARE = {0.05: (74.376, 78.899), 0.5: (57.929, 62.884)}
