"""Budai & Kovacs (2017): dimensional gain limits and the stability charts of Figs. 3 and 4."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..arrays import FloatArray
from .coulomb import critical_gain_curve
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
