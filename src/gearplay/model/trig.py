"""sin and cos of one argument in one call, for the per-sample kernels.

The hot loops evaluate a sinusoidal reference and a sinusoidal load torque at
every sample and every Runge-Kutta stage. numba lowers ``math.sin`` and
``math.cos`` to two separate calls of the C library (about 39 ns together on
the development VM); :func:`sincos` computes both from one argument reduction
and two short polynomials, and is inlined into the loop (about 6 ns).

Algorithm (fdlibm's ``__kernel_sin`` / ``__kernel_cos``, Sun Microsystems,
1993)::

    k = round(x 2/pi),   r = x - k pi/2          (Cody-Waite, 3 parts of pi/2)
    sin r = r + r^3 (S1 + z S2 + ... + z^5 S6),  z = r^2,  |r| <= pi/4
    cos r = 1 - z/2 + z^2 (C1 + z C2 + ... + z^5 C6)
    (sin x, cos x) = (sin r, cos r) rotated by k quarter turns

The first part of pi/2 has 33 significant bits, so k pi/2 is exact for
|k| < 2^20 and the reduction error stays at the rounding of r; beyond
|x| = 2^19 pi/2 (8.2e5 rad) the function falls back to ``math.sin`` /
``math.cos``. Error: within 1 ulp of the correctly rounded value plus the
reduction error of r (measured: <= 2.2e-16 absolute for |x| <= 1e3, 2.3e-13
for |x| <= 8e5, where the argument itself is only known to ulp(x) ~ 1e-10).
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit

_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00  # first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11  # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21  # next 33 bits
_REDUCE_MAX = 8.2e5  # |x| up to which the 3-part reduction is used

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit
def sincos_kernel(r):
    """(sin r, cos r) for |r| <= pi/4 [rad]: fdlibm's polynomials without argument reduction.

    Within 1 ulp of the correctly rounded values on that interval; for the
    rotation of a sine by a small angle (the Runge-Kutta stages of
    :mod:`gearplay.sim.dopri5`). Outside it the error grows: callers check.
    """
    z = r * r
    sp = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    s = r + r * z * (_S1 + z * sp)
    cp = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * cp)
    return s, c


@njit
def sincos(x):
    """(sin x, cos x) for a float x [rad]; see the module docstring for the error."""
    if not abs(x) <= _REDUCE_MAX:  # also NaN / inf
        return math.sin(x), math.cos(x)
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    s, c = sincos_kernel(r)
    q = int(k) & 3
    if q == 0:
        return s, c
    if q == 1:
        return c, -s
    if q == 2:
        return -s, -c
    return -c, s


REF_TABLE = 256  # sines of a grid: from an anchor every REF_TABLE points and a table (rotation_table)


@njit
def rotation_table(W, h):
    """sin and cos (columns 0, 1) of W b h for b < REF_TABLE [W in rad/s, h in s].

    With an anchor sincos(W m h + phase) every REF_TABLE points of a grid t = k h,
    one rotation by row k - m gives sin/cos(W k h + phase) without evaluating them:
    within the rounding of the argument (3e-15 for arguments up to 10 rad).
    """
    tab = np.zeros((REF_TABLE, 2))
    for b in range(REF_TABLE):
        sb, cb = sincos(W * (b * h))
        tab[b, 0] = sb
        tab[b, 1] = cb
    return tab


@njit
def rotate(sa, ca, tab, b):
    """sin/cos(a + W b h) from (sa, ca) = sin/cos(a) and row b of :func:`rotation_table`."""
    return sa * tab[b, 1] + ca * tab[b, 0], ca * tab[b, 1] - sa * tab[b, 0]
