"""Budai & Kovacs (2017) Sec. 3.1 (Eqs. 4, 14-16, Fig. 1): eigenvalues of the sampled map and the
frictionless stability chart.

Every function takes the dimensionless gain ``p`` and sampling time ``theta > 0`` (Eq. 2) as array_like,
broadcast together, and returns ndarrays of their broadcast shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ..arrays import FloatArray
from .sampled_map import _exp_tail, decay_double_integral, decay_integral


def _q(theta: FloatArray) -> FloatArray:
    """``1 - (1 + theta) e^{-theta} = e^{-theta} (e^theta - 1 - theta)`` without cancellation."""
    theta = np.asarray(theta, dtype=float)
    return np.exp(-theta) * _exp_tail(theta, 2)


def characteristic_coefficients(p: ArrayLike, theta: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Coefficients of the characteristic polynomial ``z^2 + a1 z + a0`` of ``A``, Eq. 14.

    ``a1 = epsilon (p - 1) + p theta - 2 = -trace(A)`` and
    ``a0 = (epsilon + 1)(1 - p theta) - p epsilon = det(A) = e^{-theta} + p (1 - (1 + theta) e^{-theta})``
    (Eq. 14 confirmed).
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    a1 = -(2.0 - decay_integral(theta) - p * decay_double_integral(theta))
    a0 = np.exp(-theta) + p * _q(theta)
    return a1, a0


def discriminant(p: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Discriminant ``delta = a1^2 - 4 a0`` of Eq. 14, Eq. 16 corrected.

    ``delta = p^2 (epsilon + theta)^2 + 2 p epsilon (theta - epsilon) + epsilon^2`` with
    ``epsilon = e^{-theta} - 1``. The printed Eq. 16 uses ``e^{-2 theta} - 2 e^{-theta} + 1`` for the terms
    that are ``epsilon^2``; it does not redefine ``epsilon``. Complex multipliers where ``delta < 0``.
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    e1 = decay_integral(theta)  # -epsilon
    e2 = decay_double_integral(theta)  # epsilon + theta
    return p**2 * e2**2 - 2.0 * p * e1 * (theta + e1) + e1**2


def characteristic_multipliers(p: ArrayLike, theta: ArrayLike) -> tuple[NDArray[np.complex128], ...]:
    """Characteristic multipliers ``z1, z2`` (eigenvalues of ``A``), Eq. 15.

    ``z_{1,2} = (epsilon (1 - p) - p theta + 2)/2 +- sqrt(delta)/2`` with ``delta`` of
    :func:`discriminant`. For complex pairs ``z1`` has the positive imaginary part. For real pairs ``|z1| >= |z2|``
    (``z1`` takes ``+sqrt(delta)``, swapped if needed so that ``z1`` is the one of larger modulus).
    """
    a1, _a0 = characteristic_coefficients(p, theta)
    delta = discriminant(p, theta)
    half_trace = -0.5 * a1
    root = 0.5 * np.sqrt(delta.astype(complex))
    z1 = half_trace + root
    z2 = half_trace - root
    swap = (delta >= 0) & (np.abs(z2) > np.abs(z1))
    z1, z2 = np.where(swap, z2, z1), np.where(swap, z1, z2)
    return z1, z2


def spectral_radius(p: ArrayLike, theta: ArrayLike) -> FloatArray:
    """``max |z_n|`` of Eq. 4; the frictionless map is asymptotically stable iff it is below 1."""
    z1, z2 = characteristic_multipliers(p, theta)
    return np.maximum(np.abs(z1), np.abs(z2))


def neimark_sacker_gain(theta: ArrayLike) -> FloatArray:
    """Gain at which a complex pair crosses ``|z| = 1`` (Neimark-Sacker boundary of Fig. 1).

    Schur-Cohn/Jury condition ``a0 = det(A) < 1`` with ``a0`` of Eq. 14::

        e^{-theta} + p (1 - (1 + theta) e^{-theta}) < 1  <=>  p < (e^theta - 1) / (e^theta - 1 - theta).

    For small ``theta`` this is ``2/theta + 1/3 + O(theta)``, i.e. ``kp tau ~ 2 b``. The eigenvalues on it are
    complex only for ``theta`` below :func:`neimark_sacker_flip_crossover`.
    """
    theta = np.asarray(theta, dtype=float)
    return np.expm1(theta) / _exp_tail(theta, 2)


def flip_gain(theta: ArrayLike) -> FloatArray:
    """Gain at which a real multiplier crosses ``z = -1`` (flip / period-doubling boundary of Fig. 1).

    Jury condition ``P(-1) = 1 - a1 + a0 > 0`` with Eq. 14 gives
    ``4 + 2 epsilon - p (theta (1 + e^{-theta}) - 2 (1 - e^{-theta})) > 0``, i.e.::

        p < 2 / (theta - 2 tanh(theta / 2)) = 2 (e^theta + 1) / sum_{n>=3} (n - 2) theta^n / n!.

    (``P(1) = p theta (1 - e^{-theta}) > 0`` holds for every ``p > 0``, so there is no fold boundary
    other than ``p = 0``; ``a0 > -1`` is implied by ``a0 > 0``.) ``p_flip ~ 24/theta^3`` for small ``theta``.
    """
    theta = np.asarray(theta, dtype=float)
    # theta (e^theta + 1) - 2 (e^theta - 1) = sum_{n>=3} (n-2) theta^n/n!,
    # evaluated as a series for small theta, directly otherwise.
    direct = theta * (np.exp(theta) + 1.0) - 2.0 * np.expm1(theta)
    small = np.abs(theta) < 1.0
    if np.any(small):
        ts = np.where(small, theta, 0.0)
        series = np.zeros_like(ts)
        term = ts**3 / 6.0  # theta^n/n! for n = 3
        for n in range(3, 45):
            series = series + (n - 2) * term
            term = term * ts / (n + 1)
        direct = np.where(small, series, direct)
    return 2.0 * (np.exp(theta) + 1.0) / direct


def real_eigenvalue_gains(theta: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Gains where ``delta = 0`` (double real multiplier), bounding the hatched regions of Fig. 1.

    ``delta`` (Eq. 16 corrected) is a quadratic in ``p`` with roots, writing ``e = 1 - e^{-theta}``::

        p_low  = e / (sqrt(theta) + sqrt(e))^2,   p_high = e / (sqrt(theta) - sqrt(e))^2.

    The multipliers are real for ``p <= p_low`` (both in ``(0, 1)``: first-order, gray hatching) and for
    ``p >= p_high`` (both negative: alternating control, red hatching where still stable, i.e. below
    :func:`flip_gain`), complex in between. Returns ``(p_low, p_high)``.
    """
    theta = np.asarray(theta, dtype=float)
    e = decay_integral(theta)
    st, se = np.sqrt(theta), np.sqrt(e)
    # sqrt(theta) - sqrt(e) = (theta - e) / (sqrt(theta) + sqrt(e)), theta - e = decay_double_integral
    diff = decay_double_integral(theta) / (st + se)
    return e / (st + se) ** 2, e / diff**2


def neimark_sacker_flip_crossover() -> float:
    """The ``theta*`` where the Neimark-Sacker and flip boundaries meet (double multiplier ``z = -1``).

    For ``theta < theta*`` the frictionless stability limit is :func:`neimark_sacker_gain`, above it
    :func:`flip_gain`. At ``theta*`` also ``p_high`` of :func:`real_eigenvalue_gains` coincides.

    Returns
    -------
    float
        ``theta* ~ 3.7``.
    """
    return float(brentq(lambda t: float(neimark_sacker_gain(t) - flip_gain(t)), 1.0, 10.0, xtol=1e-15))


@dataclass(frozen=True)
class FrictionlessBoundary:
    """Curves of the frictionless stability chart (Fig. 1), all as functions of ``theta``.

    Attributes
    ----------
    theta : ndarray
        Dimensionless sampling times, shape (n,).
    neimark_sacker : ndarray
        ``a0 = 1`` curve (:func:`neimark_sacker_gain`), shape (n,).
    flip : ndarray
        ``z = -1`` curve (:func:`flip_gain`), shape (n,).
    stable_limit : ndarray
        ``min(neimark_sacker, flip)``: stable iff ``0 < p < stable_limit`` (solid black contour).
    real_low, real_high : ndarray
        ``delta = 0`` curves (:func:`real_eigenvalue_gains`).
    """

    theta: FloatArray
    neimark_sacker: FloatArray
    flip: FloatArray
    stable_limit: FloatArray
    real_low: FloatArray
    real_high: FloatArray


def frictionless_stability_boundary(theta: ArrayLike) -> FrictionlessBoundary:
    """Stability boundary ``p(theta)`` of the frictionless sampled system (Fig. 1, Sec. 3.1).

    From the Jury (Schur-Cohn) conditions on ``z^2 + a1 z + a0`` (Eq. 14): ``P(1) > 0`` (always, for
    ``p > 0``), ``P(-1) > 0`` (:func:`flip_gain`) and ``|a0| < 1`` (:func:`neimark_sacker_gain`); ``theta``
    of shape (n,) (a scalar is taken as one point).
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    ns = neimark_sacker_gain(theta)
    fl = flip_gain(theta)
    lo, hi = real_eigenvalue_gains(theta)
    return FrictionlessBoundary(theta, ns, fl, np.minimum(ns, fl), lo, hi)


def is_stable_frictionless(p: ArrayLike, theta: ArrayLike) -> NDArray[np.bool_]:
    """``True`` where the linear map ``x_{j+1} = A x_j`` is asymptotically stable (Eq. 4, Fig. 1). Stable iff
    ``0 < p < min(p_NS, p_flip)`` (equivalently ``max |z| < 1``).
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    return (p > 0) & (p < neimark_sacker_gain(theta)) & (p < flip_gain(theta))


class EigenvalueRegime(StrEnum):
    """Regions of Fig. 1."""

    UNSTABLE = "unstable"  #: max |z| >= 1 (outside the solid black contour)
    OSCILLATORY = "oscillatory"  #: complex pair inside the unit circle (solid yellow)
    FIRST_ORDER = "first_order"  #: both real in (0, 1) (gray hatching)
    ALTERNATING = "alternating"  #: real, one or both in (-1, 0] (red hatching)


def eigenvalue_regime(p: float, theta: float) -> EigenvalueRegime:
    """Classify one point ``(theta, p)`` (floats) into the regions of Fig. 1."""
    if not bool(is_stable_frictionless(p, theta)):
        return EigenvalueRegime.UNSTABLE
    if float(discriminant(p, theta)) < 0.0:
        return EigenvalueRegime.OSCILLATORY
    z1, z2 = characteristic_multipliers(p, theta)
    if min(float(z1.real), float(z2.real)) > 0.0:
        return EigenvalueRegime.FIRST_ORDER
    return EigenvalueRegime.ALTERNATING


