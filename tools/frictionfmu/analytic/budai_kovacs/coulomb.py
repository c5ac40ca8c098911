"""Budai & Kovacs (2017) Sec. 3.3 (Eqs. 17-24): the effective continuous oscillator and the critical gain
with Coulomb friction."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from ..arrays import FloatArray
from .frictionless import (
    _q,
    characteristic_coefficients,
    discriminant,
    is_stable_frictionless,
    neimark_sacker_gain,
    real_eigenvalue_gains,
)
from .sampled_map import decay_integral


def effective_oscillator(
    p: ArrayLike, theta: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Polar form of the complex multipliers and the equivalent continuous oscillator, Eqs. 17 and 19.

    ``z_{1,2} = rho exp(+-i vartheta)`` (Eq. 17, corrected to ``vartheta = arg z1``) and::

        omega_n = sqrt(ln^2 rho + vartheta^2) / theta,   zeta = ln rho / sqrt(ln^2 rho + vartheta^2).

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time with complex multipliers (``delta < 0``).

    Returns
    -------
    rho : ndarray
        ``|z1|`` (``ln rho`` computed as ``log1p(a0 - 1)/2`` for accuracy near ``rho = 1``).
    vartheta : ndarray
        ``arg z1`` in ``(0, pi)``, rad per sample.
    omega_n : ndarray
        Natural frequency per unit of dimensionless time ``T``; multiply by ``beta = b/m`` for rad/s.
    zeta : ndarray
        Damping ratio of Eq. 18 taken with the *negative* damping sign: ``zeta > 0`` means growth.
        NaN entries where the multipliers are real.
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    a1, _a0 = characteristic_coefficients(p, theta)
    delta = discriminant(p, theta)
    complex_pair = delta < 0
    a0m1 = -decay_integral(theta) + p * _q(theta)  # a0 - 1 without the cancellation of e^{-theta} - 1
    with np.errstate(invalid="ignore", divide="ignore"):
        ln_rho = np.where(complex_pair, 0.5 * np.log1p(a0m1), np.nan)
        vartheta = np.where(complex_pair, np.arctan2(0.5 * np.sqrt(np.abs(delta)), -0.5 * a1), np.nan)
        radius = np.hypot(ln_rho, vartheta)
        omega_n = radius / theta
        zeta = ln_rho / radius
    return np.exp(ln_rho), vartheta, omega_n, zeta


def critical_amplitude(p: ArrayLike, theta: ArrayLike, sigma: ArrayLike) -> FloatArray:
    """Amplitude of the unstable limit cycle ``x_{0,cr} = Delta coth(pi ln rho / (2 vartheta))``, Eq. 23.

    ``Delta = fc/kp = sigma/p`` is the half-width of the sticking zone. Eq. 22 follows from Eq. 20: the
    half cycle of the negatively damped oscillator of Eq. 18 maps ``x0 -> (x0 - Delta) e^{kappa pi} - Delta``
    with ``kappa = zeta/sqrt(1 - zeta^2) = ln rho / vartheta``, whose fixed point is
    ``Delta coth(kappa pi / 2)``. Motions starting at rest inside it decay to sticking, outside they grow.

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time (complex multipliers, ``rho > 1``).
    sigma : array_like
        Dimensionless friction (unit of ``x``).

    Returns
    -------
    ndarray
        ``x_{0,cr}`` in the unit of ``x``; ``inf`` where ``rho <= 1`` (no growing oscillation), NaN where
        the multipliers are real.
    """
    rho, vartheta, _, _ = effective_oscillator(p, theta)
    ln_rho = np.log(rho)
    sigma = np.asarray(sigma, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = np.pi * ln_rho / (2.0 * vartheta)
        out = (sigma / np.asarray(p, dtype=float)) / np.tanh(arg)
    return np.where(ln_rho <= 0.0, np.inf, out)


def critical_gain(theta: float, sigma_over_x0: float, saturate: bool = False) -> float:
    """Largest dimensionless gain ``p`` that Coulomb friction still stabilises, Eq. 24.

    Eq. 24 reads ``p < p_cr = (x_{0,cr}/x0) p = (sigma/x0) coth(pi ln rho/(2 vartheta))``; ``rho`` and
    ``vartheta`` depend on ``p``, so ``p_cr`` is the root of::

        g(p) = p / (sigma/x0) - coth(pi ln rho(p, theta) / (2 vartheta(p, theta))) = 0

    on ``(p_NS(theta), p_high(theta))``, where the multipliers are complex with ``rho > 1``
    (``g -> -inf`` at ``p_NS``, and ``g`` increases with ``p``). Solved by Brent's method to 1e-14.

    Parameters
    ----------
    theta : float
        Dimensionless sampling time.
    sigma_over_x0 : float
        Dimensionless friction over the initial amplitude, ``m fc / (b^2 x0)``.
    saturate : bool, optional
        What to return when ``g < 0`` on the whole complex region, i.e. every complex-multiplier gain
        satisfies Eq. 24 (for ``sigma/x0 = 1`` this happens for ``theta > ~1.82``): ``p_high`` (the
        ``delta = 0`` curve, where the oscillator model of Eq. 18 stops applying) if True, NaN if False.

    Returns
    -------
    float
        ``p_cr``; NaN where Eq. 24 has no value: ``theta`` at or above the Neimark-Sacker/flip crossover
        (the frictionless limit is a flip with real multipliers), ``rho`` rounding to 1 on the whole complex
        region (``coth`` of 0), no sign change of ``g``; see also ``saturate``. It never raises for a finite
        ``theta > 0`` and ``sigma_over_x0 > 0``.
    """
    p_ns = float(neimark_sacker_gain(theta))
    _, p_high = real_eigenvalue_gains(theta)
    p_high = float(p_high)
    if not p_ns < p_high:
        return math.nan

    def arg(p: float) -> float:
        rho, vartheta, _, _ = effective_oscillator(p, theta)
        return math.pi * math.log(float(rho)) / (2.0 * float(vartheta))

    def g(p: float) -> float:
        return p / sigma_over_x0 - 1.0 / math.tanh(arg(p))

    lo = p_ns * (1.0 + 1e-12)
    hi = p_ns + (p_high - p_ns) * (1.0 - 1e-9)
    while arg(lo) <= 0.0 and lo < hi:  # small theta: rho rounds to 1 next to p_NS; step off until rho > 1
        lo = p_ns + 10.0 * (lo - p_ns)
    if not (lo < hi and arg(lo) > 0.0 and g(lo) < 0.0):  # no gain with rho > 1 (coth(0)), or no sign change
        return math.nan
    if not g(hi) > 0.0:
        return p_high if saturate else math.nan
    return float(brentq(g, lo, hi, xtol=1e-14 * p_ns, rtol=4 * np.finfo(float).eps, maxiter=200))


def critical_gain_curve(theta: ArrayLike, sigma_over_x0: float, saturate: bool = False) -> FloatArray:
    """:func:`critical_gain` over an array of ``theta`` (shape preserved)."""
    theta = np.asarray(theta, dtype=float)
    out = np.array([critical_gain(float(t), sigma_over_x0, saturate) for t in theta.ravel()])
    return out.reshape(theta.shape)


def is_stable_with_friction(p: float, theta: float, sigma_over_x0: float) -> bool:
    """Stability prediction of Sec. 3.3 for a motion starting at rest at ``x0``.

    Stable when the frictionless map is stable, or when it is unstable through a complex pair and
    ``p < p_cr`` of Eq. 24 (start inside the unstable limit cycle of Eq. 23). Real unstable multipliers
    are reported unstable (Eq. 24 does not apply there).

    Parameters
    ----------
    p, theta : float
        Dimensionless gain and sampling time.
    sigma_over_x0 : float
        ``m fc / (b^2 x0)``.

    Returns
    -------
    bool
    """
    if bool(is_stable_frictionless(p, theta)):
        return True
    if float(discriminant(p, theta)) >= 0.0:
        return False
    rho, vartheta, _, _ = effective_oscillator(p, theta)
    arg = math.pi * math.log(float(rho)) / (2.0 * float(vartheta))
    return arg <= 0.0 or p / sigma_over_x0 < 1.0 / math.tanh(arg)  # rho rounds to 1: x_cr = coth(0) = inf


