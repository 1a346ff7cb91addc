"""The vectorised batch run loop, as a template instantiated per law × vehicle × curve kind.

:mod:`glass_guidance.sim.vector` binds it (through :func:`glass_guidance.core.specialise.
specialise`, so it is compiled once per machine like the scalar integrator) to one law's,
one vehicle's and one curve kind's lane kernels (:mod:`glass_guidance.sim.vector_lanes`) and
the pair's compile-time flags. Runs advance in blocks of ``BLOCK`` lanes; every per-lane
quantity lives in one flat scratch array ``blk`` as rows of ``BLOCK`` values (structure of
arrays, row offsets compile-time multiples of ``BLOCK``), so each loop over the lanes of a
block — the step end, each inner Runge–Kutta stage, the update — is free of calls and of
possible aliasing, and LLVM turns it into SIMD code.

It integrates what :mod:`glass_guidance.sim.integrator_template` integrates (RK4 in the same
order, the tube events by :func:`glass_guidance.sim.events.tube_step`, the same metrics; the
lane kernels agree with the scalar ones to the last bits), but only for runs that end
``ok``: a lane that meets any stopping condition of the scalar loop (or an argument outside the
supported range of the call-free maths, which gives NaN) is marked in ``redo`` and its metrics
are not written; the caller runs those again on the scalar path, which assigns the status.
No recording, no measurement noise, no auxiliary outputs, course laws only.

Compile time: the lane kernels are inlined by Numba (``inline="always"``) into the lane loops
that call them, and the elementary functions (:mod:`glass_guidance.sim.fastmath`) by LLVM
(``forceinline``); the phases of a step (the step end, the inner stages, the update) are
ordinary compiled functions called once per step. Numba's IR-level inlining copies the whole
IR of an inlined function at every level it is inlined through: inlining the phases into the
step loop too, and the elementary functions at the IR level, made the course-loop variant
compile in about 16 s instead of 8 for the same speed per stage (14.5–15.1 ns; measured
earlier, in a quieter spell of the machine); inlining the step end and the inner stages alone,
10–11 s against 5–6 s (two rounds of each). The lane kernels and the two
phases that run lane loops stay IR-inlined: as LLVM-inlined calls they measured 19–28 ns per
stage (``blk`` crossing a call in a lane loop is reference counted). The glue with one caller
each, :func:`run_block` (the step loop of one block) and loading and storing a block, is
IR-inlined into :func:`run_blocks`: each compiled function is finalised (LLVM's module passes
and machine code) over everything linked into it, so a function of its own there costs one
more pass over the whole loop. The step index starts as an int64, not the literal 0, so the
event phase is compiled once, not also for the literal. The course-loop variant about a circle
then compiled in 4.6–7.5 s against 6.7–10.8 s before (``benchmarks/bench_compile.py``, five
alternating rounds on the 2-core EPYC; 2.2–4.2 s less in four of them, 0.8 s more in one), at
the same speed per stage within the machine's drift.
"""

# >>> bindings (generated per kernel; see glass_guidance.sim.vector)
LAW = POSE = RHS = POLAR = LAW_DIR = HEADING = RHS_DIR = None
STAGE_RATE = True
IDEAL = False
ROUND = False
READ_RATE = True
FILTERED = True
CALM = False
DIRECT = False
NL = 3
NV = 7
CACHE = False
# <<< bindings

import math  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from glass_guidance.geometry.kernels import CENTRE_FRACTION  # noqa: E402
from glass_guidance.sim.events import tube_step  # noqa: E402
from glass_guidance.sim.kernel import (  # noqa: E402
    M_E0,
    M_EF,
    M_EFFORT,
    M_ESS,
    M_FIRST,
    M_LAST_EXIT,
    M_MAXR,
    M_MINR,
    M_PATH,
    M_PEAK,
    M_SATFRAC,
    M_SETTLE,
    M_STATUS,
    M_TEND,
    STATUS_OK,
)
from glass_guidance.sim.vector_lanes import BLOCK, PARAM_SLOTS  # noqa: E402

B = BLOCK
# rows of the block scratch (each BLOCK values)
R_S = 0          # state s0..s3
R_K = 4          # stage derivatives k1..k4, 4 rows each
R_E = 20         # e and ė at the last step end
R_ED = 21
R_EOLD = 22      # ... and at the one before
R_EDOLD = 23
R_IN = 24        # inside the tube (1.0/0.0)
R_FIRST = 25
R_LAST = 26
R_SETTLE = 27
R_PEAK = 28
R_NSAT = 29
R_PATH = 30
R_EFFORT = 31
R_SS = 32
R_MINR = 33
R_MAXR = 34
R_E0 = 35
R_SP = 36        # the step's speed and ω² sums (RK weights)
R_W2 = 37
R_BAD = 38       # the lane left the ok path: rerun on the scalar path
R_FLAG = 39      # a tube event may lie in the last step
R_EPS = 40
R_VMAX = 41
R_LP = 42        # the law's, the curve's and the vehicle's parameters, PARAM_SLOTS rows each
R_CP = R_LP + PARAM_SLOTS
R_VP = R_CP + PARAM_SLOTS
R_T = R_VP + PARAM_SLOTS  # the stage's state t0..t3 and what the phases hand on:
R_X = R_T + 4    # pose x, y, course, speed
R_Y = R_X + 1
R_CHI = R_X + 2
R_SPD = R_X + 3
R_D = R_X + 4    # polar d, γ, e, r', r''
R_G = R_D + 1
R_EC = R_D + 2
R_R1 = R_D + 3
R_R2 = R_D + 4
R_CHID = R_D + 5  # the law's course and rate (the direction form: its direction ux, uy)
R_RATE = R_D + 6
R_HS = R_D + 7   # the direction form's heading sine and cosine
R_HC = R_D + 8
N_ROWS = R_HC + 1

# Each stage runs in three loops over the block (pose and curve, law, vehicle) that hand their
# results on through rows of the scratch: a loop's body is then short enough for the CPU to
# overlap its iterations (one long dependent chain per stage would leave it waiting on the
# latency of each elementary function in turn).


@nb.njit(inline="always", error_model="numpy")
def _phase_polar(blk, cdt, kq, inner):
    # the stage's state s + c·dt·k (the step end's own state when kq < 0), pose and polar
    # state of every lane (scalars and tuples only inside the loops: no array may cross an
    # inlined call in a lane loop, its reference count would stay a call); ``inner``
    # (literal): an inner stage, which stores only the rows its law and vehicle read
    pos = not inner or DIRECT  # x, y: the step end, the direction form's law
    polar = not inner or not DIRECT  # χ, d, r', r'': the step end, the angle form's law
    for j in range(B):
        s0 = blk[R_S * B + j]
        s1 = blk[(R_S + 1) * B + j]
        s2 = blk[(R_S + 2) * B + j]
        s3 = blk[(R_S + 3) * B + j]
        if kq >= 0:
            s0 = s0 + cdt * blk[kq + j]
            s1 = s1 + cdt * blk[kq + B + j]
            s2 = s2 + cdt * blk[kq + 2 * B + j]
            s3 = s3 + cdt * blk[kq + 3 * B + j]
        blk[R_T * B + j] = s0
        blk[(R_T + 1) * B + j] = s1
        blk[(R_T + 2) * B + j] = s2
        blk[(R_T + 3) * B + j] = s3
        cpv = (blk[R_CP * B + j], blk[(R_CP + 1) * B + j], blk[(R_CP + 2) * B + j],
               blk[(R_CP + 3) * B + j], blk[(R_CP + 4) * B + j], blk[(R_CP + 5) * B + j],
               blk[(R_CP + 6) * B + j], blk[(R_CP + 7) * B + j])
        vpv = (blk[R_VP * B + j], blk[(R_VP + 1) * B + j], blk[(R_VP + 2) * B + j],
               blk[(R_VP + 3) * B + j], blk[(R_VP + 4) * B + j], blk[(R_VP + 5) * B + j],
               blk[(R_VP + 6) * B + j], blk[(R_VP + 7) * B + j])
        x, y, chi, spd = POSE(vpv, s0, s1, s2, s3)
        d, g, e, r1, r2 = POLAR(cpv, x, y)
        if pos:
            blk[R_X * B + j] = x
            blk[R_Y * B + j] = y
        if polar:
            blk[R_CHI * B + j] = chi
            blk[R_D * B + j] = d
            blk[R_R1 * B + j] = r1
            blk[R_R2 * B + j] = r2
        if polar or CALM:  # the angle form's law, a calm batch's ground speed
            blk[R_SPD * B + j] = spd
        if DIRECT:  # compile-time: γ is unread (its atan2 is dead), the heading is needed
            sn, cs = HEADING(vpv, s0, s1, s2, s3)
            blk[R_HS * B + j] = sn
            blk[R_HC * B + j] = cs
        else:
            blk[R_G * B + j] = g
        blk[R_EC * B + j] = e


@nb.njit(inline="always", error_model="numpy")
def _phase_law(blk, inner):
    # the law's course and rate of every lane from the polar state
    for j in range(B):
        lpv = (blk[R_LP * B + j], blk[(R_LP + 1) * B + j], blk[(R_LP + 2) * B + j],
               blk[(R_LP + 3) * B + j], blk[(R_LP + 4) * B + j], blk[(R_LP + 5) * B + j],
               blk[(R_LP + 6) * B + j], blk[(R_LP + 7) * B + j])
        if DIRECT:  # compile-time: the command as a direction, in the rows of χ_d and rate
            chi_d, rate = LAW_DIR(lpv, blk[R_X * B + j] - blk[(R_CP + 1) * B + j],
                                  blk[R_Y * B + j] - blk[(R_CP + 2) * B + j],
                                  blk[R_EC * B + j])
        else:
            chi_d, rate = LAW(lpv, blk[R_D * B + j], blk[R_G * B + j], blk[R_EC * B + j],
                              blk[R_R1 * B + j], blk[R_R2 * B + j], blk[R_CHI * B + j],
                              blk[R_SPD * B + j], IDEAL, ROUND, READ_RATE)
            if inner and not STAGE_RATE:  # compile-time: the unread rate is dead code
                rate = 0.0
        blk[R_CHID * B + j] = chi_d
        blk[R_RATE * B + j] = rate


@nb.njit(inline="always", error_model="numpy")  # takes blk: no call in a lane loop
def _rhs(blk, j):
    # the vehicle's derivative of lane j at the stage's state (inlined into a lane loop: blk
    # is the loop's own array, no reference is taken)
    vpv = (blk[R_VP * B + j], blk[(R_VP + 1) * B + j], blk[(R_VP + 2) * B + j],
           blk[(R_VP + 3) * B + j], blk[(R_VP + 4) * B + j], blk[(R_VP + 5) * B + j],
           blk[(R_VP + 6) * B + j], blk[(R_VP + 7) * B + j])
    if DIRECT:  # compile-time
        return RHS_DIR(vpv, blk[R_T * B + j], blk[(R_T + 1) * B + j], blk[(R_T + 2) * B + j],
                       blk[(R_T + 3) * B + j], blk[R_HS * B + j], blk[R_HC * B + j],
                       blk[R_CHID * B + j], blk[R_RATE * B + j])
    return RHS(vpv, blk[R_T * B + j], blk[(R_T + 1) * B + j], blk[(R_T + 2) * B + j],
               blk[(R_T + 3) * B + j], blk[R_CHID * B + j], blk[R_RATE * B + j], FILTERED)


@nb.njit(inline="always", error_model="numpy")  # takes blk: no call in a lane loop
def _ground_speed(blk, j, k0, k1):
    # the ground speed |(ẋ, ẏ)| of lane j: |the pose's speed| in calm air (compile-time CALM)
    return abs(blk[R_SPD * B + j]) if CALM else math.sqrt(k0 * k0 + k1 * k1)


@nb.njit(forceinline=True, error_model="numpy")
def _finite(v):
    return (v - v) == 0.0


@nb.njit(error_model="numpy")
def _step_end(blk, dt, in_ss):
    # the step end of every lane: derivative k1, e and ė, the stop conditions, the metrics
    # and whether the tube events need the exact (scalar) update
    _phase_polar(blk, 0.0, -1, False)
    _phase_law(blk, False)
    for j in range(B):
        s0 = blk[R_S * B + j]
        s1 = blk[(R_S + 1) * B + j]
        s2 = blk[(R_S + 2) * B + j]
        s3 = blk[(R_S + 3) * B + j]
        k0, k1, k2, k3, w, sat = _rhs(blk, j)
        x = blk[R_X * B + j]
        y = blk[R_Y * B + j]
        d = blk[R_D * B + j]
        e = blk[R_EC * B + j]
        r1 = blk[R_R1 * B + j]
        chi_d = blk[R_CHID * B + j]
        rate = blk[R_RATE * B + j]
        blk[R_K * B + j] = k0
        blk[(R_K + 1) * B + j] = k1
        blk[(R_K + 2) * B + j] = k2
        blk[(R_K + 3) * B + j] = k3
        px = x - blk[(R_CP + 1) * B + j]
        py = y - blk[(R_CP + 2) * B + j]
        ddot = (px * k0 + py * k1) / d if d > 0.0 else math.nan
        if ROUND:  # compile-time: r' = 0 on a circle, ė = ḋ
            ed = ddot
        else:
            gdot = (px * k1 - py * k0) / (d * d) if d > 0.0 else math.nan
            ed = ddot - r1 * gdot
        e_old = blk[R_E * B + j]
        ed_old = blk[R_ED * B + j]
        blk[R_EOLD * B + j] = e_old
        blk[R_EDOLD * B + j] = ed_old
        blk[R_E * B + j] = e
        blk[R_ED * B + j] = ed
        gspeed = _ground_speed(blk, j, k0, k1)
        # the rates too: the call-free maths out of range (a heading beyond TRIG_LIMIT) gives
        # NaN rates, which at the last step end reach no state (the scalar path's libm has no
        # such limit); a NaN the scalar path would carry is decided there as well
        ok = (_finite(chi_d) & _finite(rate) & _finite(s0) & _finite(s1) & _finite(s2)
              & _finite(s3) & _finite(e) & _finite(k0) & _finite(k1) & _finite(k2)
              & _finite(k3) & _finite(w) & (gspeed <= blk[R_VMAX * B + j])
              & (d > CENTRE_FRACTION * (d - e)) & (d >= 2.0 * dt * gspeed))
        blk[R_BAD * B + j] = blk[R_BAD * B + j] if ok else 1.0
        blk[R_SP * B + j] = gspeed
        blk[R_W2 * B + j] = w * w
        aw = abs(w)
        ae = abs(e)
        peak = blk[R_PEAK * B + j]  # the running statistics start at 0, 0, 0, +inf, -inf
        blk[R_PEAK * B + j] = aw if aw > peak else peak
        blk[R_NSAT * B + j] = blk[R_NSAT * B + j] + sat
        ss = blk[R_SS * B + j]
        blk[R_SS * B + j] = ss + ae if in_ss else ss
        minr = blk[R_MINR * B + j]
        maxr = blk[R_MAXR * B + j]
        blk[R_MINR * B + j] = d if d < minr else minr
        blk[R_MAXR * B + j] = d if d > maxr else maxr
        # tube_step's own conditions: the tube state changed, or both ends are outside and the
        # step crossed the tube or may have grazed it (dip_into_tube)
        eps = blk[R_EPS * B + j]
        now_in = ae <= eps
        was_in = blk[R_IN * B + j] > 0.5
        dip = ((e_old * e < 0.0)
               | (not (min(abs(e_old), ae) > eps + 0.5 * dt * (abs(ed_old) + abs(ed)))))
        flag = (now_in != was_in) | ((not was_in) & dip)
        blk[R_FLAG * B + j] = 1.0 if (flag & ok) else 0.0


@nb.njit(error_model="numpy")
def _start(blk):
    # the statistics before the first step end, and the tube state at the start after it
    for j in range(B):
        blk[R_MINR * B + j] = math.inf
        blk[R_MAXR * B + j] = -math.inf


@nb.njit(error_model="numpy")
def _started(blk):
    for j in range(B):
        now_in = abs(blk[R_E * B + j]) <= blk[R_EPS * B + j]
        blk[R_IN * B + j] = 1.0 if now_in else 0.0
        blk[R_FIRST * B + j] = 0.0 if now_in else math.nan
        blk[R_SETTLE * B + j] = 0.0 if now_in else math.nan
        blk[R_LAST * B + j] = math.nan
        blk[R_E0 * B + j] = blk[R_E * B + j]
        blk[R_FLAG * B + j] = 0.0


@nb.njit(error_model="numpy")
def _events(blk, i, dt):
    # the rare lanes whose last step may hold a tube event: the shared scalar update
    alive = 0
    for j in range(B):
        if blk[R_BAD * B + j] == 0.0:
            alive += 1
        if blk[R_FLAG * B + j] != 0.0:
            inside, first, last, settle = tube_step(
                blk[R_IN * B + j] > 0.5, blk[R_FIRST * B + j], blk[R_LAST * B + j],
                blk[R_SETTLE * B + j], (i - 1) * dt, dt, blk[R_EOLD * B + j],
                blk[R_EDOLD * B + j], blk[R_E * B + j], blk[R_ED * B + j], blk[R_EPS * B + j])
            blk[R_IN * B + j] = 1.0 if inside else 0.0
            blk[R_FIRST * B + j] = first
            blk[R_LAST * B + j] = last
            blk[R_SETTLE * B + j] = settle
    return alive


@nb.njit(error_model="numpy")
def _inner_stages(blk, dt):
    # stages 2..4 at t + c·dt from s + c·dt·k_(q+1), weights 2, 2, 1
    for q in range(3):
        c = 1.0 if q == 2 else 0.5
        wt = 1.0 if q == 2 else 2.0
        kq = (R_K + 4 * q) * B
        kn = kq + 4 * B
        _phase_polar(blk, c * dt, kq, True)
        _phase_law(blk, True)
        for j in range(B):
            k0, k1, k2, k3, w, sat = _rhs(blk, j)
            blk[kn + j] = k0
            blk[kn + B + j] = k1
            blk[kn + 2 * B + j] = k2
            blk[kn + 3 * B + j] = k3
            gspeed = _ground_speed(blk, j, k0, k1)
            blk[R_SP * B + j] = blk[R_SP * B + j] + wt * gspeed
            blk[R_W2 * B + j] = blk[R_W2 * B + j] + wt * w * w
            ok = _finite(blk[R_CHID * B + j]) & _finite(blk[R_RATE * B + j])
            blk[R_BAD * B + j] = blk[R_BAD * B + j] if ok else 1.0


@nb.njit(error_model="numpy")
def _update(blk, dt):
    h6 = dt / 6.0
    for m in range(4):
        for j in range(B):
            blk[(R_S + m) * B + j] = blk[(R_S + m) * B + j] + h6 * (
                blk[(R_K + m) * B + j] + 2.0 * blk[(R_K + 4 + m) * B + j]
                + 2.0 * blk[(R_K + 8 + m) * B + j] + blk[(R_K + 12 + m) * B + j])
    for j in range(B):
        blk[R_PATH * B + j] = blk[R_PATH * B + j] + h6 * blk[R_SP * B + j]
        blk[R_EFFORT * B + j] = blk[R_EFFORT * B + j] + h6 * blk[R_W2 * B + j]


@nb.njit(inline="always", error_model="numpy")
def run_block(blk, n_steps, dt, t_ss):
    """Integrate the ``BLOCK`` lanes loaded in ``blk``; returns (samples, steady samples)."""
    t_final = n_steps * dt
    nsamp = 0.0
    ss_n = 0.0
    i = np.int64(0)  # not the literal 0: a call typed on a literal is compiled once more
    _start(blk)
    while True:
        if i == 0:
            in_ss = t_final - t_ss <= 0.0
        else:
            in_ss = i * dt >= t_final - t_ss - 1e-12
        _step_end(blk, dt, in_ss)
        if i == 0:
            _started(blk)
        nsamp += 1.0
        if in_ss:
            ss_n += 1.0
        if _events(blk, i, dt) == 0 or i >= n_steps:
            break
        _inner_stages(blk, dt)
        _update(blk, dt)
        i += 1
    return nsamp, ss_n


@nb.njit(inline="always", error_model="numpy")
def _load(blk, runs, a):
    # runs a .. a + BLOCK - 1 into the block's rows (a short last block repeats its last run)
    n = runs.s0.shape[0]
    for m in range(blk.size):  # not a slice assignment (see the scalar template's run_one)
        blk[m] = 0.0
    for j in range(B):
        r = min(a + j, n - 1)
        for m in range(runs.s0.shape[1]):
            blk[(R_S + m) * B + j] = runs.s0[r, m]
        for m in range(NL):
            blk[(R_LP + m) * B + j] = runs.lp[r, m]
        for m in range(7):
            blk[(R_CP + m) * B + j] = runs.cp[r, m]
        for m in range(NV):
            blk[(R_VP + m) * B + j] = runs.vp[r, m]
        blk[R_EPS * B + j] = runs.eps[r]
        blk[R_VMAX * B + j] = runs.v_max[r]


@nb.njit(inline="always", error_model="numpy")
def _store(blk, opts, out, redo, a, nsamp, ss_n):
    # the metrics of the block's runs that stayed ok; the others are marked in redo
    met = out.met
    for j in range(min(B, met.shape[0] - a)):
        r = a + j
        if blk[R_BAD * B + j] != 0.0:
            redo[r] = 1
            continue
        redo[r] = 0
        met[r, M_FIRST] = blk[R_FIRST * B + j]
        met[r, M_LAST_EXIT] = blk[R_LAST * B + j]
        met[r, M_SETTLE] = blk[R_SETTLE * B + j]
        met[r, M_PEAK] = blk[R_PEAK * B + j]
        met[r, M_SATFRAC] = blk[R_NSAT * B + j] / nsamp
        met[r, M_PATH] = blk[R_PATH * B + j]
        met[r, M_EFFORT] = blk[R_EFFORT * B + j]
        met[r, M_E0] = blk[R_E0 * B + j]
        met[r, M_EF] = blk[R_E * B + j]
        met[r, M_ESS] = blk[R_SS * B + j] / ss_n if ss_n > 0 else math.nan
        met[r, M_STATUS] = STATUS_OK
        met[r, M_TEND] = opts.n_steps * opts.dt
        met[r, M_MINR] = blk[R_MINR * B + j]
        met[r, M_MAXR] = blk[R_MAXR * B + j]
        out.n_done[r] = opts.n_steps


@nb.njit(nogil=True, error_model="numpy", cache=CACHE)
def run_blocks(opts, runs, out, redo):
    """Integrate the ``runs.s0.shape[0]`` runs of ``runs``
    (:class:`~glass_guidance.sim.kernel.RunInputs`) in blocks of ``BLOCK`` lanes with the
    shared ``opts`` (:class:`~glass_guidance.sim.kernel.RunOptions`); releases the GIL.

    Fills ``out.met`` and ``out.n_done`` of the runs that end ``ok``; sets ``redo`` (1) for the
    others, whose rows are left to the scalar path.
    """
    blk = np.zeros(N_ROWS * B)
    for a in range(0, runs.s0.shape[0], B):
        _load(blk, runs, a)
        nsamp, ss_n = run_block(blk, opts.n_steps, opts.dt, opts.t_ss)
        _store(blk, opts, out, redo, a, nsamp, ss_n)
