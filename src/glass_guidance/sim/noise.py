"""Counter-based measurement noise for the compiled simulator.

The noise of run ``seed`` at integration step ``k`` is a pure function of ``(seed, k)``:
two uniforms from SplitMix64 outputs number ``2k`` and ``2k + 1`` of the stream started at
``seed`` (``mix(seed + (c + 1)·φ)``, φ = 0x9E3779B97F4A7C15), turned into two independent
N(0, σ²) values by Box–Muller. No generator state is carried, so a run's noise never depends on
batching, chunking, thread count or which machine computes it.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = ["splitmix64", "position_noise", "noise_samples", "seed_at_step"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_ONE = np.uint64(1)
_TWO = np.uint64(2)
_INV53 = 1.0 / 9007199254740992.0  # 2^-53


@nb.njit(cache=True, inline="always")
def splitmix64(seed, counter):
    """Output ``counter`` (uint64) of the SplitMix64 stream seeded with ``seed`` (uint64)."""
    z = seed + (counter + _ONE) * _GOLDEN
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@nb.njit(cache=True)
def position_noise(seed, step, sigma):
    """Noise (n_x, n_y) [m] of step ``step`` (int) for run ``seed`` (uint64), std ``sigma`` [m]."""
    c = np.uint64(step) * _TWO
    u1 = (splitmix64(seed, c) >> _S11) * _INV53
    u2 = (splitmix64(seed, c + _ONE) >> _S11) * _INV53
    r = sigma * math.sqrt(-2.0 * math.log(1.0 - u1))  # 1 - u1 ∈ (0, 1]
    a = 2.0 * math.pi * u2
    return r * math.cos(a), r * math.sin(a)


@nb.njit(cache=True)
def noise_samples(seed, n_steps, sigma):
    """Array (n_steps, 2) of the noise a run with ``seed`` sees at steps 0..n_steps-1 [m]."""
    out = np.empty((n_steps, 2))
    for k in range(n_steps):
        out[k, 0], out[k, 1] = position_noise(seed, k, sigma)
    return out


def seed_at_step(seed: int, step: int) -> int:
    """The seed whose noise at step k is that of ``seed`` at step ``step + k``.

    A run continued from step ``step`` (a flight flown in pieces) then sees the same noise as
    the run flown in one piece: stream counter c of the returned seed is counter c + 2·step of
    ``seed`` (both are ``mix(seed + (c + 1)·φ)`` modulo 2^64).
    """
    return (int(seed) + 2 * int(step) * int(_GOLDEN)) % 2**64
