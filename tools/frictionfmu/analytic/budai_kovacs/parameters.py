"""Budai & Kovacs (2017): the parameters of Tables 1 and 2 (SI) and the dimensionless ones of Sec. 2.

Analytic results of Budai & Kovács (2017), sampled proportional position control with friction.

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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..arrays import FloatArray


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

    m: float = PlantParameters.m  # the same disk as Table 1, left
    b_v: float = PlantParameters.b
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


