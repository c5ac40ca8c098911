"""Kim & Singh (2005): the closed-form rest-to-rest response (Eq. 7, 11) and the bounds of Sec. 5
(Eq. 27-41)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from ..arrays import FloatArray
from .plant import ThreePulseDesign


@dataclass(frozen=True)
class Response:
    """Rest-to-rest response of the floating oscillator; arrays of the shape of ``t``.

    Attributes
    ----------
    t : ndarray
        Time [s].
    x1, v1, x2, v2 : ndarray
        Positions [m] and velocities [m/s] of the masses.
    theta, dtheta, q, dq : ndarray
        Rigid and flexible modal states [m], [m/s] (Eq. 7-8).
    """

    t: FloatArray
    x1: FloatArray
    v1: FloatArray
    x2: FloatArray
    v2: FloatArray
    theta: FloatArray
    dtheta: FloatArray
    q: FloatArray
    dq: FloatArray


def response(design: ThreePulseDesign, t: ArrayLike) -> Response:
    """Closed-form response from rest under the designed profile (Eq. 7, 11).

    Assumes mass 1 slides forward (friction ``fc``) until ``Tf`` and rests after, i.e. the friction-biased
    input is the step sum of Eq. 11; each step ``a`` at ``tau`` adds ``theta = a s^2 / (2 M)`` and
    ``q = -a (1 - cos omega s) / (M omega^2)``, ``s = t - tau > 0``; then ``x1 = theta - (m2/m1) q``,
    ``x2 = theta + q`` (Eq. 8).
    """
    p = design.plant
    M, w, r = p.total_mass, p.omega, p.m2 / p.m1
    t = np.asarray(t, dtype=float)
    a, tau = design.steps()
    s = np.maximum(t[..., None] - tau, 0.0)
    theta = np.sum(a * s**2, axis=-1) / (2.0 * M)
    dtheta = np.sum(a * s, axis=-1) / M
    q = -np.sum(a * 2.0 * np.sin(0.5 * w * s) ** 2, axis=-1) / (M * w * w)
    dq = -np.sum(a * np.sin(w * s), axis=-1) / (M * w)
    return Response(t, theta - r * q, dtheta - r * dq, theta + q, dtheta + dq, theta, dtheta, q, dq)


def _accel1(design: ThreePulseDesign, t: FloatArray, n_active: int) -> FloatArray:
    """Mass-1 acceleration from the first ``n_active`` steps, ``(1/M) sum a_j (1 + r cos omega (t - tau_j))``.

    (Eq. 36 generalised; ``r = m2/m1``.)
    """
    p = design.plant
    a, tau = design.steps()
    a, tau = a[:n_active], tau[:n_active]
    r, w = p.m2 / p.m1, p.omega
    return np.sum(a * (1.0 + r * np.cos(w * (t[..., None] - tau))), axis=-1) / p.total_mass


def mass1_velocity_minimum(design: ThreePulseDesign) -> tuple[float, float]:
    """Least mass-1 velocity on ``(0, Tf)`` away from the rest states, and where (Eq. 28-41).

    Candidates are the switching times ``T1, T2, T3`` and every sign change of the acceleration
    (Eq. 36 generalised to each of the intervals ``(0, T1), (T1, T2), (T2, T3), (T3, Tf)``), bracketed
    on a grid of 32 points per flexible period and polished by Brent's method. Between consecutive
    candidates ``v1`` is monotone; since ``v1(0) = v1(Tf) = 0``, ``v1 > 0`` on ``(0, Tf)`` iff
    ``A0 > fc`` and this minimum is positive.

    Returns
    -------
    v1_min : float
        [m/s]
    t_min : float
        [s]
    """
    T1, T2, T3 = design.times
    edges = [0.0, T1, T2, T3, design.Tf]
    w = design.plant.omega
    cand = [T1, T2, T3]
    for i in range(4):
        ta, tb = edges[i], edges[i + 1]
        if not tb > ta:
            continue
        n = max(16, math.ceil(32.0 * w * (tb - ta) / (2.0 * math.pi)))
        grid = np.linspace(ta, tb, n + 1)  # at ta, tb: one-sided limits with this interval's steps
        vals = _accel1(design, grid, i + 1)
        s = np.sign(vals)
        for j in np.nonzero(s[:-1] * s[1:] < 0.0)[0]:
            cand.append(brentq(lambda x, k=i + 1: float(_accel1(design, np.array([x]), k)[0]),
                               float(grid[j]), float(grid[j + 1]), xtol=1e-15))
        cand.extend(float(x) for x in grid[1:-1][np.nonzero(vals[1:-1] == 0.0)[0]])
    cand_arr = np.array(cand)
    v = response(design, cand_arr).v1
    i = int(np.argmin(v))
    return float(v[i]), float(cand_arr[i])


def sinc_minimum() -> float:
    """Global minimum of ``sin(x)/x``, about -0.2172, at the first root of ``tan x = x`` past pi (Eq. 31)."""
    x = brentq(lambda y: math.tan(y) - y, math.pi + 1e-9, 1.5 * math.pi - 1e-9)
    return math.sin(x) / x


def mass_ratio_bound() -> float:
    """Least ``m1/m2`` with ``g(t) > 0`` for all ``t > 0``: ``-sinc_min``, about 0.2172 (Eq. 32)."""
    return -sinc_minimum()


@dataclass(frozen=True)
class PulseBounds:
    """Feasibility of a design against Sec. 5.

    Attributes
    ----------
    a0_above_static : bool
        ``A0 > fs`` (Eq. 27, lower).
    peak_input : float
        ``max |u|`` [N]; ``within_peak`` is ``peak_input <= u_max`` (Eq. 27, upper).
    v1_min, t_v1_min : float
        Least interior mass-1 velocity [m/s] and its time [s] (Eq. 28-41).
    mass_ratio_ok : bool
        ``m1/m2 > 0.2172`` (Eq. 32): ``v1 > 0`` on the first pulse and in the coast.
    g_monotone : bool
        ``m1/m2 >= 1`` (Eq. 34).
    """

    a0_above_static: bool
    peak_input: float
    within_peak: bool
    v1_min: float
    t_v1_min: float
    mass_ratio_ok: bool
    g_monotone: bool
    A0: float
    fc: float

    @property
    def velocity_positive(self) -> bool:
        """``v1 > 0`` on ``(0, Tf)``."""
        return self.v1_min > 0.0 and self.A0 > self.fc

    @property
    def feasible(self) -> bool:
        """All of Eq. 27 and Eq. 28-41 hold."""
        return self.a0_above_static and self.within_peak and self.velocity_positive

    @property
    def violations(self) -> tuple[str, ...]:
        """Named violated conditions with their values."""
        out = []
        if not self.a0_above_static:
            out.append(f"Eq. 27: A0 = {self.A0:.6g} N <= fs")
        if not self.within_peak:
            out.append(f"Eq. 27: |u| = {self.peak_input:.6g} N > u_max")
        if not self.velocity_positive:
            out.append(f"Eq. 28-41: v1 = {self.v1_min:.4g} m/s <= 0 at t = {self.t_v1_min:.6g} s")
        return tuple(out)


def pulse_bounds(design: ThreePulseDesign) -> PulseBounds:
    """Check a design against Eq. 27 (amplitude bounds) and Eq. 28-41 (positive mass-1 velocity)."""
    p = design.plant
    v, tv = mass1_velocity_minimum(design)
    ratio = p.m1 / p.m2
    return PulseBounds(
        a0_above_static=design.A[0] > p.fs,
        peak_input=design.peak_input,
        within_peak=design.peak_input <= p.u_max,
        v1_min=v,
        t_v1_min=tv,
        mass_ratio_ok=ratio > mass_ratio_bound(),
        g_monotone=ratio >= 1.0,
        A0=design.A[0],
        fc=p.fc,
    )


