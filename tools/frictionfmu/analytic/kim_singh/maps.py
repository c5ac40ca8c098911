"""Kim & Singh (2005) Sec. 4 and 6: Eq. 26 conditioning, the paper's iteration and its contraction, and
the displacement / frequency maps of Figs. 6-7."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ..arrays import FloatArray
from .bounds import mass1_velocity_minimum, pulse_bounds
from .plant import DesignError, FloatingOscillator, ThreePulseDesign, _check_times
from .three_pulse import design_three_pulse, three_pulse_designs


def eq26_matrix(plant: FloatingOscillator, times: Sequence[float]) -> FloatArray:
    """Left-hand side of Eq. 26 in ``(A1, A2, A3)``, shape (3, 3)."""
    T1, T2, T3 = _check_times(times)
    w = plant.omega
    a1, a2 = w * (T3 - T1), w * (T3 - T2)
    return np.array([
        [-1.0, 1.0, -1.0],
        [-math.cos(a1), math.cos(a2), -1.0],
        [-math.sin(a1), math.sin(a2), 0.0],
    ])


def eq26_determinant(plant: FloatingOscillator, times: Sequence[float]) -> float:
    """``det`` of the Eq. 26 matrix in closed form, ``-4 sin(a1/2) sin(a2/2) sin((a1 - a2)/2)``.

    ``a1 = omega (T3 - T1)``, ``a2 = omega (T3 - T2)``: zero iff ``omega (T3 - T1)``, ``omega (T3 - T2)``
    (Eq. 43) or ``omega (T2 - T1)`` is a multiple of ``2 pi``.
    """
    T1, T2, T3 = _check_times(times)
    w = plant.omega
    a1, a2 = w * (T3 - T1), w * (T3 - T2)
    return -4.0 * math.sin(0.5 * a1) * math.sin(0.5 * a2) * math.sin(0.5 * (a1 - a2))


def eq26_condition(plant: FloatingOscillator, times: Sequence[float]) -> float:
    """2-norm condition number of the Eq. 26 matrix."""
    return float(np.linalg.cond(eq26_matrix(plant, times)))


def singular_frequencies(times: Sequence[float], omega_max: float) -> FloatArray:
    """Frequencies ``0 < omega <= omega_max`` [rad/s] at which Eq. 26 is singular (Eq. 43, completed)."""
    T1, T2, T3 = _check_times(times)
    out: set[float] = set()
    for width in (T3 - T1, T3 - T2, T2 - T1):
        n = 1
        while 2.0 * math.pi * n / width <= omega_max:
            out.add(round(2.0 * math.pi * n / width, 12))
            n += 1
    return np.array(sorted(out))


def paper_iteration_map(plant: FloatingOscillator, d: float, times: Sequence[float], Tc: float) -> float:
    """One pass of the paper's Sec. 4 iteration, ``Tc -> Phi(Tc)`` [s]; NaN if Eq. 16 has no root.

    ``q(T3), dq(T3)`` from Eq. 25, ``A1..A3`` affine in ``A0`` from Eq. 26, ``A0`` from Eq. 16 (the root
    with the least positive ``dtheta(T3)``), the new coast time from Eq. 19. Used to explain where the
    iteration fails (:func:`paper_contraction`), not to design.
    """
    T1, T2, T3 = _check_times(times)
    M, fc, w = plant.total_mass, plant.fc, plant.omega
    E = eq26_matrix(plant, times)
    q3 = fc * (1.0 - math.cos(w * Tc)) / (w * w * M)
    dq3 = -fc * math.sin(w * Tc) / (w * M)
    col0 = -np.array([1.0, math.cos(w * T3), math.sin(w * T3)])
    col1 = np.array([0.0, fc * math.cos(w * T3) - fc + w * w * M * q3, fc * math.sin(w * T3) - w * M * dq3])
    a, b = np.linalg.solve(E, np.column_stack([col0, col1])).T
    L = np.array([T3 - T1, T3 - T2])
    # theta(T3), dtheta(T3) (Eq. 17-18) as functions of A0
    th = np.poly1d([(T3**2 - a[0] * L[0] ** 2 + a[1] * L[1] ** 2) / (2 * M),
                    (-b[0] * L[0] ** 2 + b[1] * L[1] ** 2 - fc * T3**2) / (2 * M)])
    dth = np.poly1d([(T3 - a[0] * L[0] + a[1] * L[1]) / M, (-b[0] * L[0] + b[1] * L[1] - fc * T3) / M])
    roots = (th + M / (2 * fc) * dth * dth - d).roots
    v = [float(dth(x.real)) for x in np.atleast_1d(roots) if abs(x.imag) <= 1e-12 * max(1.0, abs(x.real))]
    v = [x for x in v if x > 0.0]
    return M * min(v) / fc if v else math.nan


def paper_contraction(design: ThreePulseDesign, rel_step: float = 1e-6) -> float:
    """``Phi'(Tc)`` of the paper's iteration at the design's coast time (central difference).

    The fixed-point iteration converges locally iff ``|Phi'| < 1``; with ``Phi' < -1`` the iterates
    oscillate with growing amplitude about the design.
    """
    h = rel_step * design.Tc
    f = [paper_iteration_map(design.plant, design.d, design.times, design.Tc + s * h) for s in (1.0, -1.0)]
    return (f[0] - f[1]) / (2.0 * h)


# ------------------------------------------------------------------------------------------------
# the paper's maps: Fig. 6 (amplitudes vs displacement) and Fig. 7 (amplitudes vs frequency)


@dataclass(frozen=True)
class DisplacementMap:
    """Least-``Tc`` designs along a displacement sweep (Fig. 6).

    Attributes
    ----------
    d : ndarray, shape (n,)
        [m]
    A : ndarray, shape (n, 4)
        ``A0..A3`` [N]
    Tf, v1_min, peak_input : ndarray, shape (n,)
        [s], [m/s], [N]
    """

    d: FloatArray
    A: FloatArray
    Tf: FloatArray
    v1_min: FloatArray
    peak_input: FloatArray


def displacement_map(plant: FloatingOscillator, times: Sequence[float], d: ArrayLike) -> DisplacementMap:
    """Amplitudes, final time, least mass-1 velocity and peak input versus ``d`` (Fig. 6)."""
    d = np.asarray(d, dtype=float)
    rows = []
    for di in d:
        x = design_three_pulse(plant, float(di), times)
        rows.append((*x.A, x.Tf, mass1_velocity_minimum(x)[0], x.peak_input))
    arr = np.array(rows)
    return DisplacementMap(d, arr[:, :4], arr[:, 4], arr[:, 5], arr[:, 6])


@dataclass(frozen=True)
class DisplacementBounds:
    """Admissible displacements for given pulse widths (Fig. 6, Sec. 6).

    Attributes
    ----------
    d_min : float
        Smallest ``d`` with ``v1 > 0`` on ``(0, Tf)``: the lower root of ``v1_min(d) = 0`` [m].
    d_max : float
        Largest ``d`` with ``max |u| <= u_max`` [m].
    d_a0_static : float
        ``d`` at which ``A0 = fs`` (Eq. 27, lower) [m], NaN if not crossed in the window.
    """

    d_min: float
    d_max: float
    d_a0_static: float


def displacement_bounds(
    plant: FloatingOscillator, times: Sequence[float], d_lo: float = 1e-4, d_hi: float = 1.0, n: int = 80,
) -> DisplacementBounds:
    """Bounds on the displacement for the given pulse widths (Fig. 6: paper 0.0039 m and 0.278 m).

    Samples ``v1_min(d)``, ``max |u|(d)`` and ``A0(d)`` of the least-``Tc`` design on a log grid in
    ``[d_lo, d_hi]`` and refines the first crossing of each by Brent's method.
    """
    def design(d: float) -> ThreePulseDesign:
        return design_three_pulse(plant, d, times)

    def v1(d: float) -> float:
        return mass1_velocity_minimum(design(d))[0]

    def peak(d: float) -> float:
        return design(d).peak_input - plant.u_max

    def a0(d: float) -> float:
        return design(d).A[0] - plant.fs

    grid = np.geomspace(d_lo, d_hi, n)

    def first_rise(f) -> float:
        vals = np.array([f(float(x)) for x in grid])
        for i in range(n - 1):
            if vals[i] <= 0.0 < vals[i + 1]:
                return float(brentq(f, grid[i], grid[i + 1], xtol=1e-13, rtol=1e-13))
        return math.nan

    return DisplacementBounds(first_rise(v1), first_rise(peak), first_rise(a0))


@dataclass(frozen=True)
class FrequencyMap:
    """Designs along a sweep of the flexible frequency (Fig. 7).

    Attributes
    ----------
    omega : ndarray, shape (n,)
        [rad/s]
    n_designs : ndarray of int, shape (n,)
        Number of designs (roots of Eq. 16) in the search window.
    A, Tf : ndarray, shape (n, 4) and (n,)
        Least-``Tc`` design [N], [s] (NaN where none).
    feasible : ndarray of bool, shape (n,)
        The least-``Tc`` design satisfies Sec. 5.
    A_feasible, Tf_feasible : ndarray
        Least-``Tc`` *feasible* design (NaN where none).
    contraction : ndarray, shape (n,)
        Least ``|Phi'(Tc)|`` of the paper's iteration over all designs at that frequency: the iteration
        has an attracting fixed point iff it is < 1 (:func:`paper_contraction`).
    cond : ndarray, shape (n,)
        Condition number of the Eq. 26 matrix.
    """

    omega: FloatArray
    n_designs: NDArray[np.int_]
    A: FloatArray
    Tf: FloatArray
    feasible: NDArray[np.bool_]
    A_feasible: FloatArray
    Tf_feasible: FloatArray
    contraction: FloatArray
    cond: FloatArray


def frequency_map(
    plant: FloatingOscillator, times: Sequence[float], d: float, omega: ArrayLike,
) -> FrequencyMap:
    """Designs versus the flexible frequency, masses and friction fixed (Fig. 7)."""
    omega = np.asarray(omega, dtype=float)
    n = omega.size
    A = np.full((n, 4), np.nan)
    Af = np.full((n, 4), np.nan)
    Tf, Tff, contr, cond = (np.full(n, np.nan) for _ in range(4))
    nd = np.zeros(n, dtype=int)
    feas = np.zeros(n, dtype=bool)
    for i, w in enumerate(omega):
        pw = plant.with_omega(float(w))
        cond[i] = eq26_condition(pw, times)
        designs = three_pulse_designs(pw, d, times)
        nd[i] = len(designs)
        if not designs:
            continue
        A[i], Tf[i] = designs[0].A, designs[0].Tf
        ok = [pulse_bounds(x).feasible for x in designs]
        feas[i] = ok[0]
        if any(ok):
            x = designs[ok.index(True)]
            Af[i], Tff[i] = x.A, x.Tf
        with np.errstate(all="ignore"):
            c = [abs(paper_contraction(x)) for x in designs]
        c = [x for x in c if math.isfinite(x)]
        contr[i] = min(c) if c else math.nan
    return FrequencyMap(omega, nd, A, Tf, feas, Af, Tff, contr, cond)


@dataclass(frozen=True)
class IterationFailureBand:
    """Frequency band around an Eq. 43 singularity where the paper's iteration cannot converge.

    Attributes
    ----------
    omega_singular : float
        The singular frequency inside the band [rad/s].
    omega_lo, omega_hi : float
        Band edges, ``|Phi'(Tc)| = 1`` at the (unique) design [rad/s].
    cond_lo, cond_hi : float
        Condition number of the Eq. 26 matrix at the edges.
    """

    omega_singular: float
    omega_lo: float
    omega_hi: float
    cond_lo: float
    cond_hi: float


def iteration_failure_band(
    plant: FloatingOscillator, times: Sequence[float], d: float, omega_singular: float,
    half_width: float = 10.0, step: float = 0.25,
) -> IterationFailureBand:
    """Where the fixed-point iteration of Sec. 4 is repelling around ``omega_singular`` (Fig. 7).

    Follows the design branch from ``omega_singular -+ half_width`` towards ``omega_singular`` (at each
    frequency the design nearest in ``Tf`` to the previous one) until ``|Phi'(Tc)| >= 1``, and refines
    each edge by Brent's method on ``|Phi'(Tc)| - 1`` along the branch.
    """
    def branch(w: float, tf_ref: float) -> tuple[float, float]:
        designs = three_pulse_designs(plant.with_omega(w), d, times)
        if not designs:
            raise DesignError(f"no design at omega = {w} rad/s")
        x = min(designs, key=lambda y: abs(y.Tf - tf_ref))
        with np.errstate(all="ignore"):
            return abs(paper_contraction(x)) - 1.0, x.Tf

    edges = []
    for sign in (-1.0, 1.0):
        w_out = omega_singular + sign * half_width
        tf = design_three_pulse(plant.with_omega(w_out), d, times).Tf
        f_out, tf = branch(w_out, tf)
        if not f_out < 0.0:
            raise DesignError(f"paper's iteration not attracting at omega = {w_out} rad/s")
        n = max(1, math.ceil(half_width / step))
        for i in range(1, n + 1):
            w_in = omega_singular + sign * (half_width - i * half_width / n)
            f_in, tf_in = branch(w_in, tf)
            if not f_in < 0.0:
                break
            w_out, tf = w_in, tf_in
        else:
            raise DesignError(f"paper's iteration attracting up to omega = {omega_singular} rad/s")
        tf_edge = tf
        lo, hi = sorted((w_out, w_in))
        edges.append(float(brentq(lambda x, r=tf_edge: branch(x, r)[0], lo, hi, xtol=1e-9)))
    return IterationFailureBand(omega_singular, edges[0], edges[1],
                                eq26_condition(plant.with_omega(edges[0]), times),
                                eq26_condition(plant.with_omega(edges[1]), times))
