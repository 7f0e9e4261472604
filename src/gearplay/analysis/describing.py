"""Describing functions (sinusoidal-input, fundamental harmonic) of the drive's nonlinearities.

For an input x = A sin(theta) a nonlinearity's output y(theta) is replaced by its fundamental,
y ~ b_1 sin(theta) + a_1 cos(theta), and the describing function is the complex gain
N(A) = (b_1 + j a_1) / A, with b_1 = (1/pi) int y sin, a_1 = (1/pi) int y cos over one period
(Gelb & Vander Velde 1968, ch. 2). Closed forms:

* **dead zone** of half-width delta and unit slope (the elastic mesh's gap,
  y = x - delta sign(x) for |x| > delta, else 0), a = delta / A::

      N_dz(A) = 1 - (2/pi) (asin a + a sqrt(1 - a^2)),   A > delta;   0 otherwise

* the **elastic mesh**, T_e = k dz(x) + c x' 1(|x| > delta) (spring and damper engaged beyond
  the dead zone; the "never pulls" clamp left out): the damper's fundamental has the same factor,
  so N_mesh(A, omega) = (k + j omega c) N_dz(A);
* **rigid backlash** (hysteresis; Tustin 1947, Gelb & Vander Velde table): the output follows the
  input at a distance b (half the play) while driven and stays where it is in the gap, r = b / A::

      Re N_bl = (1/pi) (pi/2 + asin(1 - 2 r) + 2 (1 - 2 r) sqrt(r (1 - r)))
      Im N_bl = -(4/pi) r (1 - r),                                    A > b;   0 otherwise

  (the phase lag: the output is late by the time it takes the input to cross the play);
* **Coulomb friction** of level F on a speed of amplitude V (a relay): N_c(V) = 4 F / (pi V);
* **saturation** at +-L, unit slope, l = L / A: N_sat(A) = (2/pi) (asin l + l sqrt(1 - l^2)),
  A > L; 1 otherwise.

:func:`fourier_df` computes N(A) of any nonlinearity (with memory: pass the output over a
period) by the numerical Fourier integral; the tests hold the closed forms to it and to
python-control's ``describing_function`` and ``friction_backlash_nonlinearity``.
"""

from __future__ import annotations

import math

import numpy as np


def _ratio(limit, A):
    A = np.asarray(A, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(A > limit, limit / np.where(A > 0, A, 1.0), 1.0)


def dead_zone_df(A, delta: float):
    """N_dz(A) of the unit-slope dead zone of half-width ``delta`` [unit of x] (module docstring).

    Parameters
    ----------
    A : float or array
        Input amplitude, same unit as ``delta``, > 0.
    delta : float
        Half-width of the dead zone (the gap beta / N of the mesh, load side), >= 0.

    Returns
    -------
    float or array
        Real, in [0, 1): 0 for A <= delta, 1 - (2/pi)(asin a + a sqrt(1 - a^2)) with a = delta / A.
    """
    a = _ratio(delta, A)
    out = 1.0 - (2.0 / math.pi) * (np.arcsin(a) + a * np.sqrt(np.clip(1.0 - a * a, 0.0, None)))
    return out if np.ndim(out) else float(out)


def mesh_df(A, w, stiffness: float, damping: float, delta: float):
    """N_mesh(A, omega) = (k + j omega c) N_dz(A) of the engaged elastic mesh (module docstring).

    Parameters
    ----------
    A : float or array
        Amplitude of the load-side deflection theta_m / N - theta_l [rad].
    w : float or array
        omega [rad/s].
    stiffness, damping : float
        k [N m/rad], c [N m s/rad], load side.
    delta : float
        beta / N [rad], the dead zone's half-width on the load side.

    Returns
    -------
    complex or array
        [N m/rad].
    """
    return (stiffness + 1j * np.asarray(w) * damping) * dead_zone_df(A, delta)


def backlash_df(A, b: float):
    """N_bl(A) of the rigid backlash (hysteresis) of half-width ``b`` (Tustin; module docstring).

    Parameters
    ----------
    A : float or array
        Input amplitude (the driving shaft's angle, motor side) [rad], > 0.
    b : float
        Half the play, beta [rad].

    Returns
    -------
    complex or array
        0 for A <= b; otherwise Re in (0, 1), Im <= 0 (a phase lag).
    """
    r = _ratio(b, A)
    re = (math.pi / 2 + np.arcsin(1.0 - 2.0 * r) + 2.0 * (1.0 - 2.0 * r) * np.sqrt(np.clip(r * (1.0 - r), 0.0, None))) / math.pi
    im = -(4.0 / math.pi) * r * (1.0 - r)
    out = np.where(np.asarray(A) > b, re + 1j * im, 0.0 + 0.0j)
    return out if np.ndim(out) else complex(out)


def coulomb_df(V, level: float):
    """N_c(V) = 4 F / (pi V) of Coulomb friction F sign(v) for a speed amplitude ``V`` [rad/s] (real, [N m s/rad])."""
    V = np.asarray(V, dtype=float)
    with np.errstate(divide="ignore"):
        out = 4.0 * level / (math.pi * V)
    return out if np.ndim(out) else float(out)


def saturation_df(A, limit: float):
    """N_sat(A) of the unit-slope saturation at +-``limit`` (1 for A <= limit; module docstring)."""
    l = _ratio(limit, A)  # noqa: E741
    out = (2.0 / math.pi) * (np.arcsin(l) + l * np.sqrt(np.clip(1.0 - l * l, 0.0, None)))
    return out if np.ndim(out) else float(out)


def fourier_df(output, A: float) -> complex:
    """The describing function of a sampled output by the numerical Fourier integral.

    Parameters
    ----------
    output : array, shape (n,)
        y(theta_i) over one period of the input A sin(theta), theta_i = 2 pi i / n (a
        nonlinearity with memory: its periodic steady state).
    A : float
        The input amplitude.

    Returns
    -------
    complex
        (b_1 + j a_1) / A with b_1 = (2/n) sum y sin(theta_i), a_1 = (2/n) sum y cos(theta_i)
        (the rectangle rule, spectrally accurate for a smooth periodic y).
    """
    y = np.asarray(output, dtype=float)
    th = 2.0 * math.pi * np.arange(y.size) / y.size
    b1 = 2.0 * np.mean(y * np.sin(th))
    a1 = 2.0 * np.mean(y * np.cos(th))
    return complex(b1, a1) / A


def backlash_output(A: float, b: float, n: int = 4096) -> np.ndarray:
    """The hysteresis backlash's periodic output over one period of A sin(theta) (for :func:`fourier_df`).

    The output y follows x - b while x rises past y + b, x + b while x falls below y - b, and
    holds in between; started on the rising branch at theta = -pi/2 (x = -A, y = -A + b) and run
    over two periods (the second is periodic).
    """
    th = -math.pi / 2 + 2.0 * math.pi * np.arange(2 * n) / n
    x = A * np.sin(th)
    y = np.empty_like(x)
    cur = -A + b
    for i, xi in enumerate(x):
        if xi - b > cur:
            cur = xi - b
        elif xi + b < cur:
            cur = xi + b
        y[i] = cur
    # one period on theta_i = 2 pi i / n: the second period, rotated to start at theta = 0
    last = y[n:]
    return np.roll(last, -(n // 4))
