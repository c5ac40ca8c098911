"""Analytic results of Budai & Kovács (2017), sampled proportional position control with friction.

Reference: Cs. Budai, L. L. Kovács, "On the Stability of Digital Position Control with Viscous Damping and
Coulomb Friction", Periodica Polytechnica Mechanical Engineering 61(4), 2017.

The plant (Eq. 1) is a mass ``m`` with viscous damping ``b`` and Coulomb friction ``fc`` under a sampled
P law with zero-order hold::

    m x''(t) + b x'(t) + fc sgn(x'(t)) = -kp x(t_j),   t in [t_j, t_j + tau),  t_j = j tau.

With ``beta = b/m`` and the dimensionless time ``T = beta t`` it becomes Eq. 2::

    x''(T) + x'(T) + sigma sgn(x'(T)) = -p x_j,   theta = beta tau,  p = m kp / b^2,  sigma = m fc / b^2,

where the prime is ``d/dT``. Note that ``x`` keeps its unit (rad for the rotating disk of Table 1), so
``sigma`` has the unit of ``x`` and ``sigma/x0`` is dimensionless; ``x' = dx/dT = (dx/dt)/beta``.

Corrections to the printed equations (conversion typos, re-derived here):

* Eq. 16: the printed text redefines ``epsilon = e^{-2 theta} - 2 e^{-theta} + 1``; that expression is
  ``epsilon^2`` with the ``epsilon = e^{-theta} - 1`` of Eq. 3 (lost superscripts). The discriminant of
  Eq. 14 is ``delta = p^2 (epsilon^2 + 2 theta epsilon + theta^2) + p (2 theta epsilon - 2 epsilon^2)
  + epsilon^2 = p^2 (epsilon + theta)^2 + 2 p epsilon (theta - epsilon) + epsilon^2``.
* Eq. 17: ``tan(vartheta) = arg(z1)`` should read ``vartheta = arg(z1)`` (``tan vartheta = Im z1/Re z1``).
* Eq. 19: with the dimensionless ``theta`` the frequency ``omega_n`` is per unit of ``T``; the dimensional
  value is ``beta omega_n = sqrt(ln^2 rho + vartheta^2)/tau``. Eq. 18 is the continuous oscillator with
  *negative* damping ``+2 zeta omega_n x'`` (``zeta > 0`` when ``rho > 1``).
* Eq. 24: ``p_cr = (sigma/x0) coth(pi ln rho / (2 vartheta))`` is implicit, because ``rho`` and
  ``vartheta`` depend on ``p``; the critical gain is the root of ``p x0 / sigma = coth(...)`` above the
  Neimark-Sacker gain (see :func:`critical_gain`).
* Eq. 4 writes ``|z_n| < 1 <=> Re(s_k) < 0, k = 1, 2, 3, ...``; with ``z = exp(s theta)`` there are only
  two multipliers, the ``k`` index counts the aliases ``s + 2 pi i k / theta``.

The module knows nothing of FMUs and plots nothing; every function is plain numerics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

FloatArray = NDArray[np.float64]

__all__ = [
    "TABLE1",
    "TABLE1_EFFECTIVE",
    "TABLE2_POINTS",
    "ControlPoint",
    "EffectiveViscousParameters",
    "EigenvalueRegime",
    "Fig3Boundaries",
    "Fig4Boundaries",
    "FrictionlessBoundary",
    "PlantParameters",
    "characteristic_coefficients",
    "characteristic_multipliers",
    "coulomb_effective_damping",
    "critical_amplitude",
    "critical_gain",
    "critical_gain_curve",
    "decay_double_integral",
    "decay_integral",
    "describing_function_gain_limit",
    "dimensionless_friction",
    "dimensionless_gain",
    "dimensionless_time",
    "discriminant",
    "effective_oscillator",
    "eigenvalue_regime",
    "epsilon",
    "fig3_boundaries",
    "fig4_boundaries",
    "flip_gain",
    "friction_gain_limit",
    "friction_magnitude",
    "friction_vector",
    "frictionless_gain_limit",
    "frictionless_stability_boundary",
    "is_stable_describing_function",
    "is_stable_frictionless",
    "is_stable_with_friction",
    "neimark_sacker_flip_crossover",
    "neimark_sacker_gain",
    "proportional_gain",
    "real_eigenvalue_gains",
    "sampled_map",
    "sampling_time",
    "spectral_radius",
    "transition_matrix",
]


# --------------------------------------------------------------------------------------------------
# Parameters (Tables 1 and 2), SI units
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of Eq. 1 (Table 1, left), SI units.

    Attributes
    ----------
    m : float
        Generalized mass (inertia of the disk), kg m^2. Table 1: 758 g cm^2 = 7.58e-5 kg m^2.
    b : float
        Viscous damping, N m s (per rad). Table 1: 0.1 mNm s = 1e-4 N m s.
    fc : float
        Coulomb friction torque, N m. Table 1: 10.5 mNm = 1.05e-2 N m.
    x0 : float
        Initial position, rad. Table 1: 0.4 rad.
    v0 : float
        Initial velocity, rad/s. Table 1: 0.
    """

    m: float = 7.58e-5
    b: float = 1.0e-4
    fc: float = 1.05e-2
    x0: float = 0.4
    v0: float = 0.0

    @property
    def beta(self) -> float:
        """Decay rate ``beta = b/m`` of the velocity, 1/s (Sec. 2)."""
        return self.b / self.m


@dataclass(frozen=True)
class EffectiveViscousParameters:
    """Sampled-data system with the describing-function damping (Table 1, right), SI units.

    Attributes
    ----------
    m : float
        Generalized mass, kg m^2.
    b_v : float
        Inherent viscous damping, N m s.
    b_c : float
        Effective viscous damping of the Coulomb friction, ``4 fc / (pi v0)`` (Eq. 10), N m s.
        Table 1: 0.41187 mNm s.
    x0 : float
        Initial position, rad (Table 1: 0).
    v0 : float
        Initial velocity, rad/s; also the velocity amplitude ``V`` of Eq. 10 (Table 1: 32.4593 rad/s).
    """

    m: float = 7.58e-5
    b_v: float = 1.0e-4
    b_c: float = 4.1187e-4
    x0: float = 0.0
    v0: float = 32.4593

    @property
    def b(self) -> float:
        """Total damping ``b = b_v + b_C`` used in place of ``b`` in Sec. 3.1, N m s."""
        return self.b_v + self.b_c


@dataclass(frozen=True)
class ControlPoint:
    """A sampling time and proportional gain of Table 2.

    Attributes
    ----------
    tau : float
        Sampling time, s.
    kp : float
        Proportional gain, N m / rad.
    """

    tau: float
    kp: float


TABLE1 = PlantParameters()
TABLE1_EFFECTIVE = EffectiveViscousParameters()

#: Table 2 control parameter pairs (tau in s, kp in N m/rad).
TABLE2_POINTS: dict[str, ControlPoint] = {
    "A": ControlPoint(tau=2.0e-3, kp=0.5),
    "B": ControlPoint(tau=1.25e-3, kp=0.75),
    "C": ControlPoint(tau=4.0e-3, kp=0.285),
    "D": ControlPoint(tau=0.33e-3, kp=0.6),
    "E": ControlPoint(tau=1.5e-3, kp=0.3),
    "F": ControlPoint(tau=0.5e-3, kp=0.1),
}


# --------------------------------------------------------------------------------------------------
# Dimensionless parameters (Sec. 2) and their inverses
# --------------------------------------------------------------------------------------------------


def dimensionless_time(tau: ArrayLike, b: float, m: float) -> FloatArray:
    """Dimensionless sampling time ``theta = beta tau = b tau / m`` (Sec. 2).

    Parameters
    ----------
    tau : array_like
        Sampling time, s.
    b : float
        Viscous damping, N m s.
    m : float
        Mass (inertia), kg m^2.

    Returns
    -------
    ndarray
        ``theta``, same shape as ``tau``.
    """
    return np.asarray(tau, dtype=float) * (b / m)


def sampling_time(theta: ArrayLike, b: float, m: float) -> FloatArray:
    """Inverse of :func:`dimensionless_time`: ``tau = theta m / b`` in s."""
    return np.asarray(theta, dtype=float) * (m / b)


def dimensionless_gain(kp: ArrayLike, b: float, m: float) -> FloatArray:
    """Dimensionless proportional gain ``p = m kp / b^2`` (Eq. 2).

    Parameters
    ----------
    kp : array_like
        Proportional gain, N m / rad.
    b, m : float
        Viscous damping (N m s) and mass (kg m^2).

    Returns
    -------
    ndarray
        ``p``, same shape as ``kp``.
    """
    return np.asarray(kp, dtype=float) * (m / b**2)


def proportional_gain(p: ArrayLike, b: float, m: float) -> FloatArray:
    """Inverse of :func:`dimensionless_gain`: ``kp = p b^2 / m`` in N m / rad."""
    return np.asarray(p, dtype=float) * (b**2 / m)


def dimensionless_friction(fc: ArrayLike, b: float, m: float) -> FloatArray:
    """Dimensionless friction ``sigma = m fc / b^2`` (Eq. 2), in the unit of ``x`` (rad).

    Parameters
    ----------
    fc : array_like
        Coulomb friction, N m.
    b, m : float
        Viscous damping (N m s) and mass (kg m^2).
    """
    return np.asarray(fc, dtype=float) * (m / b**2)


def friction_magnitude(sigma: ArrayLike, b: float, m: float) -> FloatArray:
    """Inverse of :func:`dimensionless_friction`: ``fc = sigma b^2 / m`` in N m."""
    return np.asarray(sigma, dtype=float) * (b**2 / m)


# --------------------------------------------------------------------------------------------------
# Round-off safe exponential remainders used by the closed-form solution
# --------------------------------------------------------------------------------------------------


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
    :func:`frictionfmu.analytic.sampled_friction_sim.simulate_sampled_p_control`.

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


# --------------------------------------------------------------------------------------------------
# Eigenvalues and the frictionless stability chart (Sec. 3.1, Eqs. 4, 14-16, Fig. 1)
# --------------------------------------------------------------------------------------------------


def _q(theta: FloatArray) -> FloatArray:
    """``1 - (1 + theta) e^{-theta} = e^{-theta} (e^theta - 1 - theta)`` without cancellation."""
    theta = np.asarray(theta, dtype=float)
    return np.exp(-theta) * _exp_tail(theta, 2)


def characteristic_coefficients(p: ArrayLike, theta: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Coefficients of the characteristic polynomial ``z^2 + a1 z + a0`` of ``A``, Eq. 14.

    ``a1 = epsilon (p - 1) + p theta - 2 = -trace(A)`` and
    ``a0 = (epsilon + 1)(1 - p theta) - p epsilon = det(A) = e^{-theta} + p (1 - (1 + theta) e^{-theta})``
    (Eq. 14 confirmed).

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time (broadcast together).

    Returns
    -------
    a1, a0 : ndarray
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    a1 = -(2.0 - decay_integral(theta) - p * decay_double_integral(theta))
    a0 = np.exp(-theta) + p * _q(theta)
    return a1, a0


def discriminant(p: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Discriminant ``delta = a1^2 - 4 a0`` of Eq. 14, Eq. 16 corrected.

    ``delta = p^2 (epsilon + theta)^2 + 2 p epsilon (theta - epsilon) + epsilon^2`` with
    ``epsilon = e^{-theta} - 1``. The printed Eq. 16 uses ``e^{-2 theta} - 2 e^{-theta} + 1`` for the terms
    that are ``epsilon^2``; it does not redefine ``epsilon``.

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time.

    Returns
    -------
    ndarray
        ``delta``; complex multipliers where ``delta < 0``.
    """
    p, theta = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(theta, dtype=float))
    e1 = decay_integral(theta)  # -epsilon
    e2 = decay_double_integral(theta)  # epsilon + theta
    return p**2 * e2**2 - 2.0 * p * e1 * (theta + e1) + e1**2


def characteristic_multipliers(p: ArrayLike, theta: ArrayLike) -> tuple[NDArray[np.complex128], ...]:
    """Characteristic multipliers ``z1, z2`` (eigenvalues of ``A``), Eq. 15.

    ``z_{1,2} = (epsilon (1 - p) - p theta + 2)/2 +- sqrt(delta)/2`` with ``delta`` of
    :func:`discriminant`. For complex pairs ``z1`` has the positive imaginary part.

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time.

    Returns
    -------
    z1, z2 : ndarray of complex
        ``|z1| >= |z2|`` for real pairs (``z1`` takes ``+sqrt(delta)``; swapped if needed so that ``z1`` is
        the one of larger modulus).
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

    For small ``theta`` this is ``2/theta + 1/3 + O(theta)``, i.e. ``kp tau ~ 2 b``.

    Parameters
    ----------
    theta : array_like
        Dimensionless sampling time, ``> 0``.

    Returns
    -------
    ndarray
        ``p_NS(theta)``; the eigenvalues on it are complex only for ``theta`` below
        :func:`neimark_sacker_flip_crossover`.
    """
    theta = np.asarray(theta, dtype=float)
    return np.expm1(theta) / _exp_tail(theta, 2)


def flip_gain(theta: ArrayLike) -> FloatArray:
    """Gain at which a real multiplier crosses ``z = -1`` (flip / period-doubling boundary of Fig. 1).

    Jury condition ``P(-1) = 1 - a1 + a0 > 0`` with Eq. 14 gives
    ``4 + 2 epsilon - p (theta (1 + e^{-theta}) - 2 (1 - e^{-theta})) > 0``, i.e.::

        p < 2 / (theta - 2 tanh(theta / 2)) = 2 (e^theta + 1) / sum_{n>=3} (n - 2) theta^n / n!.

    (``P(1) = p theta (1 - e^{-theta}) > 0`` holds for every ``p > 0``, so there is no fold boundary
    other than ``p = 0``; ``a0 > -1`` is implied by ``a0 > 0``.)

    Parameters
    ----------
    theta : array_like
        Dimensionless sampling time, ``> 0``.

    Returns
    -------
    ndarray
        ``p_flip(theta)``; ``~ 24/theta^3`` for small ``theta``.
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
    :func:`flip_gain`), complex in between.

    Parameters
    ----------
    theta : array_like
        Dimensionless sampling time, ``> 0``.

    Returns
    -------
    p_low, p_high : ndarray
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
    ``p > 0``), ``P(-1) > 0`` (:func:`flip_gain`) and ``|a0| < 1`` (:func:`neimark_sacker_gain`).

    Parameters
    ----------
    theta : array_like, shape (n,)
        Dimensionless sampling times, ``> 0``.

    Returns
    -------
    FrictionlessBoundary
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    ns = neimark_sacker_gain(theta)
    fl = flip_gain(theta)
    lo, hi = real_eigenvalue_gains(theta)
    return FrictionlessBoundary(theta, ns, fl, np.minimum(ns, fl), lo, hi)


def is_stable_frictionless(p: ArrayLike, theta: ArrayLike) -> NDArray[np.bool_]:
    """``True`` where the linear map ``x_{j+1} = A x_j`` is asymptotically stable (Eq. 4, Fig. 1).

    Parameters
    ----------
    p, theta : array_like
        Dimensionless gain and sampling time (broadcast).

    Returns
    -------
    ndarray of bool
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
    """Classify ``(theta, p)`` into the regions of Fig. 1.

    Parameters
    ----------
    p, theta : float
        Dimensionless gain and sampling time.

    Returns
    -------
    EigenvalueRegime
    """
    if not bool(is_stable_frictionless(p, theta)):
        return EigenvalueRegime.UNSTABLE
    if float(discriminant(p, theta)) < 0.0:
        return EigenvalueRegime.OSCILLATORY
    z1, z2 = characteristic_multipliers(p, theta)
    if min(float(z1.real), float(z2.real)) > 0.0:
        return EigenvalueRegime.FIRST_ORDER
    return EigenvalueRegime.ALTERNATING


# --------------------------------------------------------------------------------------------------
# Effective continuous oscillator and the critical gain with Coulomb friction (Sec. 3.3, Eqs. 17-24)
# --------------------------------------------------------------------------------------------------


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
        ``p_cr``; NaN where Eq. 24 does not apply (``theta`` at or above the Neimark-Sacker/flip crossover,
        where the frictionless limit is a flip with real multipliers; see also ``saturate``).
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
    if not g(lo) < 0.0:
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
    return p / sigma_over_x0 < 1.0 / math.tanh(arg)


# --------------------------------------------------------------------------------------------------
# Describing function (Sec. 3.2, Eqs. 5-13)
# --------------------------------------------------------------------------------------------------


def coulomb_effective_damping(fc: ArrayLike, V: ArrayLike) -> FloatArray:
    """Describing function of Coulomb friction as a viscous coefficient, ``b_C = N(V) = 4 fc/(pi V)``, Eq. 10.

    Parameters
    ----------
    fc : array_like
        Coulomb friction, N m.
    V : array_like
        Velocity amplitude, rad/s (Eq. 13: ``V = v0``).

    Returns
    -------
    ndarray
        ``b_C`` in N m s. Table 1: ``fc = 10.5 mNm``, ``V = 32.4593 rad/s`` gives 0.41187 mNm s.
    """
    return 4.0 * np.asarray(fc, dtype=float) / (np.pi * np.asarray(V, dtype=float))


# --------------------------------------------------------------------------------------------------
# Dimensional limits and the stability charts of Figs. 3 and 4
# --------------------------------------------------------------------------------------------------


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
    """DF stability prediction (Sec. 3.2): the frictionless test of Eq. 4 with ``b = b_v + b_C``.

    Parameters
    ----------
    tau : array_like
        Sampling time, s.
    kp : array_like
        Proportional gain, N m/rad.
    m, b_v, b_c : float
        Mass (kg m^2), inherent and effective (Eq. 10) viscous damping (N m s). ``b_c`` is held fixed, as
        in Table 1, although the describing function depends on the velocity amplitude.

    Returns
    -------
    ndarray of bool
    """
    b = b_v + b_c
    return is_stable_frictionless(dimensionless_gain(kp, b, m), dimensionless_time(tau, b, m))


def friction_gain_limit(tau: ArrayLike, m: float, b: float, fc: float, x0: float) -> FloatArray:
    """Critical ``kp`` (N m/rad) with Coulomb friction, Eq. 24 in dimensional form.

    Parameters
    ----------
    tau : array_like
        Sampling time, s.
    m, b, fc : float
        Mass (kg m^2), viscous damping (N m s), Coulomb friction (N m).
    x0 : float
        Initial position at rest, rad.

    Returns
    -------
    ndarray
        ``kp_cr(tau)``, same shape as ``tau``.
    """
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
