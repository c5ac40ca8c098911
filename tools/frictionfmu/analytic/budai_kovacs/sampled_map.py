"""Budai & Kovacs (2017) Eq. 3: the exact sampled map of the loop over one sampling period, with
round-off safe exponential remainders."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..arrays import FloatArray


def _exp_tail(x: FloatArray, n: int) -> FloatArray:
    """``e^x - sum_{k<n} x^k/k!`` without cancellation: Taylor series for ``|x| < 1``, direct otherwise."""
    x = np.asarray(x, dtype=float)
    direct = np.exp(x) - sum(x**k / math.factorial(k) for k in range(n))
    small = np.abs(x) < 1.0
    if np.any(small):
        xs = np.where(small, x, 0.0)
        term = xs**n / math.factorial(n)
        series = term.copy()
        for k in range(n + 1, n + 40):  # |x|<1: 40 terms are far below round-off
            term = term * xs / k
            series = series + term
        direct = np.where(small, series, direct)
    return direct


def decay_integral(h: ArrayLike) -> FloatArray:
    """``1 - e^{-h} = int_0^h e^{-s} ds = -epsilon(h)`` (accurate for small ``h``)."""
    return -np.expm1(-np.asarray(h, dtype=float))


def decay_double_integral(h: ArrayLike) -> FloatArray:
    """``h - 1 + e^{-h} = int_0^h (1 - e^{-s}) ds = epsilon(h) + h`` (accurate for small ``h``)."""
    return _exp_tail(-np.asarray(h, dtype=float), 2)


def epsilon(theta: ArrayLike) -> FloatArray:
    """``epsilon = e^{-theta} - 1`` of Eq. 3 (negative for ``theta > 0``)."""
    return np.expm1(-np.asarray(theta, dtype=float))


# --------------------------------------------------------------------------------------------------
# The sampled map (Eq. 3)
# --------------------------------------------------------------------------------------------------


def transition_matrix(p: ArrayLike, theta: ArrayLike) -> FloatArray:
    r"""State-transition matrix ``A(p, theta)`` of the sampled map, Eq. 3.

    Derivation (closed form of Eq. 2 over one sampling period). On ``T in [T_j, T_j + theta)`` with
    direction ``s = sgn(x')`` fixed, Eq. 2 is ``x'' + x' = c`` with the constant
    ``c = -p x_j - sigma s``. With ``h = T - T_j``::

        x'(h) = c + (x'_j - c) e^{-h},
        x(h)  = x_j + c h + (x'_j - c)(1 - e^{-h}).

    At ``h = theta``, with ``epsilon = e^{-theta} - 1`` (so ``1 - e^{-theta} = -epsilon``)::

        x_{j+1}  = x_j - epsilon x'_j + c (theta + epsilon)
                 = (1 - p (epsilon + theta)) x_j - epsilon x'_j - sigma (epsilon + theta) s,
        x'_{j+1} = (1 + epsilon) x'_j - epsilon c
                 = p epsilon x_j + (epsilon + 1) x'_j + sigma epsilon s,

    i.e. ``x_{j+1} = A x_j - a s`` with the ``A`` and ``a`` printed in Eq. 3 (confirmed, no typo). The
    entries are evaluated with ``-epsilon = 1 - e^{-theta}`` and ``epsilon + theta = theta - 1 + e^{-theta}``
    computed without cancellation (:func:`decay_integral`, :func:`decay_double_integral`).

    Parameters
    ----------
    p : array_like
        Dimensionless gain ``m kp / b^2``.
    theta : array_like
        Dimensionless sampling time ``b tau / m``.

    Returns
    -------
    ndarray, shape ``broadcast(p, theta).shape + (2, 2)``
        ``[[1 - p (epsilon + theta), -epsilon], [p epsilon, epsilon + 1]]`` acting on ``[x_j, x'_j]``.
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    e1 = decay_integral(theta)  # -epsilon
    e2 = decay_double_integral(theta)  # epsilon + theta
    A = np.empty((*p.shape, 2, 2))
    A[..., 0, 0] = 1.0 - p * e2
    A[..., 0, 1] = e1
    A[..., 1, 0] = -p * e1
    A[..., 1, 1] = 1.0 - e1
    return A


def friction_vector(sigma: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Friction vector ``a(sigma, theta) = [sigma (epsilon + theta), -sigma epsilon]`` of Eq. 3.

    Parameters
    ----------
    sigma : array_like
        Dimensionless friction ``m fc / b^2`` (unit of ``x``).
    theta : array_like
        Dimensionless sampling time.

    Returns
    -------
    ndarray, shape ``broadcast(sigma, theta).shape + (2,)``
        Enters as ``x_{j+1} = A x_j - a sgn(x')``; see :func:`transition_matrix` for the derivation.
    """
    sigma, theta = np.broadcast_arrays(np.asarray(sigma, dtype=float), np.asarray(theta, dtype=float))
    a = np.empty((*sigma.shape, 2))
    a[..., 0] = sigma * decay_double_integral(theta)
    a[..., 1] = sigma * decay_integral(theta)
    return a


def sampled_map(state: ArrayLike, p: float, theta: float, sigma: float, direction: float) -> FloatArray:
    """One step of the switched map, Eq. 3: ``x_{j+1} = A x_j - a sgn(x')``.

    Valid only when the velocity keeps the sign ``direction`` during the whole period (no reversal,
    no sticking); the exact event-driven simulator is
    :func:`frictionfmu.analytic.budai_kovacs.simulate_sampled_p_control`.

    Parameters
    ----------
    state : array_like, shape (2,) or (..., 2)
        ``[x_j, x'_j]``; ``x`` in the unit of ``sigma``, ``x' = dx/dT``.
    p, theta, sigma : float
        Dimensionless gain, sampling time and friction.
    direction : float
        ``sgn(x')`` during the period, +1 or -1 (0 gives the frictionless map).

    Returns
    -------
    ndarray, same shape as ``state``
    """
    state = np.asarray(state, dtype=float)
    A = transition_matrix(p, theta)
    return state @ A.T - friction_vector(sigma, theta) * direction


