"""Budai & Kovacs (2017): dimensional gain limits and the stability charts of Figs. 3 and 4."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ..arrays import FloatArray
from .coulomb import critical_gain_curve
from .describing_function import coulomb_effective_damping
from .frictionless import flip_gain, frictionless_stability_boundary, is_stable_frictionless, neimark_sacker_gain
from .parameters import (
    TABLE1,
    TABLE1_EFFECTIVE,
    EffectiveViscousParameters,
    PlantParameters,
    dimensionless_friction,
    dimensionless_gain,
    dimensionless_time,
    proportional_gain,
)


def frictionless_gain_limit(tau: ArrayLike, m: float, b: float) -> FloatArray:
    """Largest stable ``kp`` (N m/rad) without friction at sampling time ``tau`` (s), Sec. 3.1.

    ``kp = (b^2/m) min(p_NS, p_flip)(theta = b tau/m)``; ``~ 2 b/tau + b^2/(3 m)`` for small ``tau``.
    """
    theta = dimensionless_time(tau, b, m)
    return proportional_gain(np.minimum(neimark_sacker_gain(theta), flip_gain(theta)), b, m)


def describing_function_gain_limit(tau: ArrayLike, m: float, b_v: float, b_c: float) -> FloatArray:
    """DF stability limit (Sec. 3.2): the frictionless limit with ``b = b_v + b_C``, kp in N m/rad."""
    return frictionless_gain_limit(tau, m, b_v + b_c)


def is_stable_describing_function(
    tau: ArrayLike, kp: ArrayLike, m: float, b_v: float, b_c: float
) -> NDArray[np.bool_]:
    """DF stability prediction (Sec. 3.2) at ``tau`` (s), ``kp`` (N m/rad): the frictionless test of Eq. 4 with
    ``b = b_v + b_C`` (N m s, inherent and effective by Eq. 10; mass ``m`` in kg m^2). ``b_c`` is held fixed,
    as in Table 1, although the describing function depends on the velocity amplitude."""
    b = b_v + b_c
    return is_stable_frictionless(dimensionless_gain(kp, b, m), dimensionless_time(tau, b, m))


def describing_function_velocity(kp: ArrayLike, m: float, x0: float) -> FloatArray:
    """Velocity amplitude ``V = A omega`` (Sec. 3.2) of the loop's motion from rest at ``x0`` (rad): the
    harmonic ``x = x0 cos(omega t)`` at the loop's frequency ``omega = sqrt(kp/m)``, so ``V = x0 sqrt(kp/m)``
    (rad/s). At point A's gain (0.5 N m/rad) with Table 1 it is 32.487 rad/s, the paper's ``v0 = 32.4593`` of
    Table 1 (right) to 0.09 % (the paper's value is the damped frequency's, ``sqrt(kp/m - (b/2m)^2)``)."""
    return float(x0) * np.sqrt(np.asarray(kp, dtype=float) / m)


def is_stable_describing_function_from_rest(
    tau: ArrayLike, kp: ArrayLike, m: float, b: float, fc: float, x0: float
) -> NDArray[np.bool_]:
    """DF stability prediction (Sec. 3.2) for the loop started from rest at ``x0``: the frictionless test with
    ``b + b_C``, ``b_C = N(V) = 4 fc / (pi V)`` (Eq. 10) at the velocity amplitude of each gain's own motion,
    ``V = x0 sqrt(kp/m)`` (:func:`describing_function_velocity`). SI units as in
    :func:`is_stable_describing_function`."""
    b_c = coulomb_effective_damping(fc, describing_function_velocity(kp, m, x0))
    return is_stable_describing_function(tau, kp, m, b, b_c)


def describing_function_gain_limit_from_rest(tau: ArrayLike, m: float, b: float, fc: float, x0: float) -> FloatArray:
    """The largest ``kp`` (N m/rad) that :func:`is_stable_describing_function_from_rest` calls stable, at each
    sampling time ``tau`` (s): the root of ``kp = describing_function_gain_limit(tau, m, b, b_C(kp))`` (one
    root: ``b_C`` falls as ``kp`` grows, and so does the limit for sampling times below the NS/flip
    crossover); NaN where no root is bracketed."""

    def excess(kp: float, t: float) -> float:
        b_c = float(coulomb_effective_damping(fc, describing_function_velocity(kp, m, x0)))
        return float(describing_function_gain_limit(t, m, b, b_c)) - kp

    out = []
    for t in np.atleast_1d(np.asarray(tau, dtype=float)):
        lo = float(frictionless_gain_limit(t, m, b))
        hi = 2.0 * lo
        while math.isfinite(hi) and excess(hi, t) > 0.0:
            hi *= 2.0
        ok = excess(lo, t) > 0.0 and math.isfinite(hi)
        out.append(float(brentq(excess, lo, hi, args=(t,), xtol=1e-14, rtol=1e-13)) if ok else math.nan)
    return np.asarray(out)


def friction_gain_limit(tau: ArrayLike, m: float, b: float, fc: float, x0: float) -> FloatArray:
    """Critical ``kp`` (N m/rad) with Coulomb friction, Eq. 24 in dimensional form: ``kp_cr(tau)`` at the
    sampling times ``tau`` (s) for mass ``m`` (kg m^2), damping ``b`` (N m s), friction ``fc`` (N m) and the
    initial position at rest ``x0`` (rad)."""
    theta = dimensionless_time(tau, b, m)
    sigma_over_x0 = float(dimensionless_friction(fc, b, m)) / x0
    return proportional_gain(critical_gain_curve(theta, sigma_over_x0), b, m)


@dataclass(frozen=True)
class Fig3Boundaries:
    """Curves of the dimensionless chart of Fig. 3 (``sigma/x0`` fixed), functions of ``theta``.

    Attributes
    ----------
    theta : ndarray, shape (n,)
    frictionless : ndarray, shape (n,)
        Stability limit without friction (yellow region below it).
    friction : ndarray, shape (n,)
        Upper edge of the Eq. 24 region (green hatched extension between the two): ``p_cr`` where Eq. 24
        has a root, else ``p_high`` (the whole complex region is stabilised, see :func:`critical_gain`
        with ``saturate=True``); NaN at and above the NS/flip crossover ``theta* ~ 3.72``.
    real_low, real_high : ndarray, shape (n,)
        ``delta = 0`` curves of Fig. 1.
    sigma_over_x0 : float
    """

    theta: FloatArray
    frictionless: FloatArray
    friction: FloatArray
    real_low: FloatArray
    real_high: FloatArray
    sigma_over_x0: float


def fig3_boundaries(theta: ArrayLike, sigma_over_x0: float = 1.0) -> Fig3Boundaries:
    """Stability boundaries of Fig. 3 (dimensionless, default ``sigma/x0 = 1``).

    Parameters
    ----------
    theta : array_like, shape (n,)
        Dimensionless sampling times, ``> 0``.
    sigma_over_x0 : float, optional
        ``m fc / (b^2 x0)``.

    Returns
    -------
    Fig3Boundaries
    """
    fb = frictionless_stability_boundary(theta)
    return Fig3Boundaries(
        theta=fb.theta,
        frictionless=fb.stable_limit,
        friction=critical_gain_curve(fb.theta, sigma_over_x0, saturate=True),
        real_low=fb.real_low,
        real_high=fb.real_high,
        sigma_over_x0=float(sigma_over_x0),
    )


@dataclass(frozen=True)
class Fig4Boundaries:
    """Curves of the dimensional chart of Fig. 4, ``kp`` (N m/rad) as functions of ``tau`` (ms).

    Attributes
    ----------
    tau_ms : ndarray, shape (n,)
        Sampling time, ms.
    frictionless : ndarray, shape (n,)
        Sec. 3.1 limit with ``b`` only (yellow).
    friction : ndarray, shape (n,)
        Eq. 24 limit with Coulomb friction from rest at ``x0`` (green).
    describing_function : ndarray, shape (n,)
        Sec. 3.2 limit with ``b_v + b_C`` (gray hatching).
    """

    tau_ms: FloatArray
    frictionless: FloatArray
    friction: FloatArray
    describing_function: FloatArray


def fig4_boundaries(
    tau_ms: ArrayLike,
    plant: PlantParameters = TABLE1,
    effective: EffectiveViscousParameters = TABLE1_EFFECTIVE,
) -> Fig4Boundaries:
    """Stability boundaries of Fig. 4 with the Table 1 parameters.

    Parameters
    ----------
    tau_ms : array_like, shape (n,)
        Sampling times in ms.
    plant : PlantParameters, optional
        ``m, b, fc, x0`` (Table 1, left).
    effective : EffectiveViscousParameters, optional
        ``b_v, b_c`` (Table 1, right).

    Returns
    -------
    Fig4Boundaries
    """
    tau_ms = np.atleast_1d(np.asarray(tau_ms, dtype=float))
    tau = tau_ms * 1e-3
    return Fig4Boundaries(
        tau_ms=tau_ms,
        frictionless=frictionless_gain_limit(tau, plant.m, plant.b),
        friction=friction_gain_limit(tau, plant.m, plant.b, plant.fc, plant.x0),
        describing_function=describing_function_gain_limit(tau, effective.m, effective.b_v, effective.b_c),
    )
