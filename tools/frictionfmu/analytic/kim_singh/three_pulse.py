"""Three-pulse design of Kim & Singh (2005) Sec. 3-4 (Eq. 11-26).

Analytic results of Kim & Singh (2005), three-pulse pulse-amplitude control under Coulomb friction.

Reference: J.-J. Kim, T. Singh, "Controller Design for Flexible Systems With Friction: Pulse Amplitude
Control", J. Dyn. Sys., Meas., Control 127, 2005, Sec. 2-6 (Eq. 1-43).

The floating oscillator (Eq. 1-2) has the input ``u`` and the friction ``f`` on mass 1::

    m1 x1'' + k (x1 - x2) = u - f,     m2 x2'' + k (x2 - x1) = 0.

While mass 1 slides forward ``f = fc``; the three-pulse input of Fig. 2(a) is ``u = A0`` on ``[0, T1)``,
``A0 - A1`` on ``[T1, T2)``, ``A0 - A1 + A2`` on ``[T2, T3)`` and 0 after (Eq. 13), and the system then
coasts to rest at ``Tf``. With ``M = m1 + m2``, ``r = m2/m1`` and the modal coordinates of Eq. 8,
``x1 = theta - r q``, ``x2 = theta + q``, the net force ``F = u - fc [1 - H(t - Tf)]`` (Eq. 11) drives
``theta'' = F/M`` and ``q'' + omega^2 q = -F/M`` (Eq. 7), ``omega^2 = k M / (m1 m2)``.

This module solves the design by a formulation independent of the paper's iteration (Sec. 4, which the
C core ``src_c/control/pulse_design.c`` follows): for a trial final time ``Tf`` the transfer-function
conditions Eq. 13, 14, 15 and the final-time relation Eq. 19 are *linear* in ``A0..A3`` (a constant
4x4 matrix), so the amplitudes follow from one linear solve, and the rigid-body condition Eq. 16,
``theta(Tf) = d``, is a scalar equation in ``Tf`` whose roots are bracketed on a grid and polished
with :func:`scipy.optimize.brentq`. All roots in the search window are returned; the paper's
optimisation ("minimise Tc subject to Eq. 16, 19, 25, 26") is solved globally by taking the root with
the least coast time (optionally among the feasible ones), because the five equations in five
unknowns leave only isolated solutions.

Corrections to the converted text (each re-derived from Eq. 7):

* Eq. 6: the stiffness term is ``K x``, not ``K x'``. Eq. 3 needs ``|u_s| > fs`` / ``|u_s| <= fs``.
* Eq. 22-24 use the coast-local time ``t' = t - T3``; Eq. 23 prints ``cos omega(1 - Tc)``, it is
  ``cos omega(t' - Tc)``; Eq. 24 prints ``q(3 Delta t), dq(3 Delta t)`` for ``q(T3), dq(T3)`` and omits
  the ``H(t' - Tc)`` term (it holds for ``t' <= Tc``). Eq. 20, 21, 25, 26 check out as printed.
* Eq. 28 omits the final step ``+ fc g(t - Tf) H(t - Tf)`` (immaterial on ``(0, Tf)``).
* Eq. 37 lists one family of extremum times only; ``sin(omega t + phi) = -C/D`` also has
  ``omega t + phi = pi - asin(-C/D) + 2 n pi``, and ``phi`` of Eq. 38 needs its quadrant (atan2).
* After Eq. 41: the coast velocity is ``v1 = fc g(Tf - t) / M``, monotonically decreasing if
  ``m1/m2 >= 1`` (Eq. 34), not "if ``m1/m2 < 1``". The claim that ``A2 > 0`` guarantees ``v1 > 0`` on
  ``(T2, T3)`` does not hold in general; :func:`mass1_velocity_minimum` checks every interval.
* Eq. 43 is incomplete: ``det(Eq. 26) = -4 sin(a1/2) sin(a2/2) sin((a1 - a2)/2)`` with
  ``a1 = omega (T3 - T1)``, ``a2 = omega (T3 - T2)``, so ``omega (T2 - T1) = 2 n pi`` is singular too
  (it coincides with ``omega (T3 - T2) = 2 n pi`` for the paper's equal pulse widths).

Findings (Table 1 plant; printed by ``tests/test_kim_singh_design.py``):

* Main case ``d = 0.1 m``, ``T = 0.1, 0.2, 0.3 s``: ``A = 571.5507, 787.8572, 659.0024, 442.6959 N``,
  ``Tf = 0.718865 s``; the least mass-1 velocity is the coast minimum ``fc g_min / M = 0.0374 m/s``.
* Fig. 6 (``T = 0.04, 0.08, 0.12 s``): ``v1_min = 0`` at ``d = 0.003816 m`` (paper 0.0039; ``A2`` changes
  sign at 0.003859 m), ``A0 = u_max`` at ``d = 0.277848 m`` (paper 0.278).
* Fig. 7 (``d = 0.1 m``, same ``T``; the paper does not state them, Eq. 43 and the band imply them):
  the paper's iteration fails for ``76.16 < omega < 81.21 rad/s`` because its fixed point is repelling,
  ``Phi'(Tc) < -1`` (the iterates settle on a period-2 cycle or run away), around the Eq. 43
  singularity ``omega (T3 - T1) = 2 pi`` at 78.54 rad/s; Eq. 26 has ``cond ~ 14`` at the band edges, so
  it is not ill-conditioning that stops it. The direct formulation finds feasible designs at every
  frequency of the band, the singular one included (there both Eq. 26 and ``B`` are singular).

The module knows nothing of FMUs and plots nothing; every function is plain numerics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, minimize_scalar

from ..arrays import FloatArray
from .bounds import pulse_bounds
from .plant import DesignError, FloatingOscillator, PulseTimes, ThreePulseDesign, _check_times


def zero_placement_matrix(plant: FloatingOscillator, times: Sequence[float]) -> FloatArray:
    """Left-hand side of Eq. 13, 14, 15 and 19 in the unknowns ``(A0, A1, A2, A3)``.

    Rows: ``A0 - A1 + A2 - A3 = 0`` (Eq. 13); ``Re G(j omega) = 0`` (Eq. 14); ``Im G(j omega) = 0``
    (Eq. 15); ``A1 T1 - A2 T2 + A3 T3 = fc Tf`` (Eq. 19). The matrix does not depend on ``Tf``.

    Returns
    -------
    ndarray, shape (4, 4)
    """
    T1, T2, T3 = _check_times(times)
    w = plant.omega
    return np.array([
        [1.0, -1.0, 1.0, -1.0],
        [1.0, -math.cos(w * T1), math.cos(w * T2), -math.cos(w * T3)],
        [0.0, -math.sin(w * T1), math.sin(w * T2), -math.sin(w * T3)],
        [0.0, T1, -T2, T3],
    ])


def _rhs(plant: FloatingOscillator, Tf: FloatArray) -> FloatArray:
    """Right-hand sides of Eq. 13, 14, 15, 19 for final times ``Tf``, shape (4, n)."""
    w, fc = plant.omega, plant.fc
    Tf = np.atleast_1d(np.asarray(Tf, dtype=float))
    return np.vstack([
        np.zeros_like(Tf), fc * 2.0 * np.sin(0.5 * w * Tf) ** 2, -fc * np.sin(w * Tf), fc * Tf,
    ])


def amplitudes_for_final_time(plant: FloatingOscillator, times: Sequence[float], Tf: float) -> FloatArray:
    """Amplitudes ``A0..A3`` [N] that cancel the flexible poles and end the coast at ``Tf`` [s].

    Solves Eq. 13, 14, 15 and 19 (see :func:`zero_placement_matrix`); Eq. 16 is not imposed.
    """
    B = zero_placement_matrix(plant, times)
    return np.linalg.solve(B, _rhs(plant, np.array([Tf]))[:, 0])


def _theta_weights(times: PulseTimes, Tf: FloatArray) -> FloatArray:
    """Weights ``c`` with ``2 M theta(Tf) = c . A - fc Tf^2`` (rigid mode at rest time), shape (4, n)."""
    T1, T2, T3 = times
    return np.vstack([Tf**2, -((Tf - T1) ** 2), (Tf - T2) ** 2, -((Tf - T3) ** 2)])


def rigid_final_position(
    plant: FloatingOscillator, times: Sequence[float], A: ArrayLike, Tf: float,
) -> float:
    """Rigid-body position ``theta(Tf)`` [m] under the biased input of Eq. 11 (left side of Eq. 16).

    ``theta(Tf) = [(A0 - fc) Tf^2 - A1 (Tf - T1)^2 + A2 (Tf - T2)^2 - A3 (Tf - T3)^2] / (2 M)``, which with
    Eq. 13 and 19 equals ``theta(T3) + M dtheta(T3)^2 / (2 fc)`` of Eq. 16-18.
    """
    tm = _check_times(times)
    c = _theta_weights(tm, np.array([float(Tf)]))[:, 0]
    return float((c @ np.asarray(A, dtype=float) - plant.fc * Tf**2) / (2.0 * plant.total_mass))


def _default_tf_max(plant: FloatingOscillator, d: float, times: PulseTimes) -> float:
    """Search window for ``Tf``: any design with ``|u| <= u_max`` has ``M dtheta(T3) <= (u_max - fc) T3``,
    hence ``Tc <= (u_max - fc) T3 / fc``; twice the pure-coast time covers infeasible designs too."""
    M, fc = plant.total_mass, plant.fc
    tc = max((plant.u_max - fc) * times.T3 / fc, 2.0 * math.sqrt(2.0 * M * d / fc))
    return times.T3 + tc + 4.0 * math.pi / plant.omega


def three_pulse_designs(
    plant: FloatingOscillator, d: float, times: Sequence[float], tf_max: float | None = None,
) -> list[ThreePulseDesign]:
    """Every three-pulse design for the move ``0 -> d`` with ``T3 < Tf <= tf_max``, least ``Tc`` first.

    For each trial ``Tf`` the amplitudes follow from Eq. 13, 14, 15, 19 (linear, constant matrix
    ``B``), and Eq. 16 becomes the scalar residual ``theta(Tf) - d``; its sign changes on a grid of
    16 points per flexible period (refined geometrically towards ``Tc = 0``) are polished by Brent's
    method. If ``B`` is singular (rank 3, e.g.
    ``omega T1 = pi``, ``omega T2 = 2 pi``, ``omega T3 = 3 pi``), Eq. 13-15, 19 are consistent only at
    isolated ``Tf`` (roots of the left-null-vector condition) and the null-space component of ``A`` is
    then fixed by Eq. 16.

    Parameters
    ----------
    plant : FloatingOscillator
    d : float
        Displacement [m], ``d > 0``.
    times : sequence of 3 float
        Switching times ``T1 < T2 < T3`` [s].
    tf_max : float, optional
        Upper end of the search window [s]; default covers every design within ``u_max``.

    Returns
    -------
    list of ThreePulseDesign
        Sorted by coast time. Roots closer together than the grid spacing may be missed.
    """
    tm = _check_times(times)
    if not (math.isfinite(d) and d > 0.0):
        raise ValueError(f"d = {d!r} m, allowed 0 < d < inf")
    M, fc, w = plant.total_mass, plant.fc, plant.omega
    t_hi = _default_tf_max(plant, d, tm) if tf_max is None else float(tf_max)
    h = min(math.pi / (8.0 * w), (t_hi - tm.T3) / 64.0)
    # uniform in Tf, plus geometric points close to T3 for the short coasts of small moves
    grid = tm.T3 + np.concatenate([
        np.geomspace(1e-9 * tm.T3, h, 48, endpoint=False),
        h * np.arange(1, math.ceil((t_hi - tm.T3) / h) + 1),
    ])

    B = zero_placement_matrix(plant, tm)
    U, S, Vt = np.linalg.svd(B)
    designs: list[ThreePulseDesign] = []
    if S[-1] > 1e-12 * S[0]:
        Binv = np.linalg.inv(B)

        def amps(tf: FloatArray) -> FloatArray:
            return Binv @ _rhs(plant, tf)

        def resid(tf: FloatArray) -> FloatArray:
            A = amps(tf)
            return (np.sum(_theta_weights(tm, tf) * A, axis=0) - fc * tf**2) / (2.0 * M) - d

        roots = _bracket_roots(lambda x: float(resid(np.array([x]))[0]), grid, resid(grid))
        for tf in roots:
            designs.append(_make(plant, d, tm, amps(np.array([tf]))[:, 0], tf))
    else:
        left, null = U[:, -1], Vt[-1]
        pinv = np.linalg.pinv(B, rcond=1e-10)

        def consistency(tf: FloatArray) -> FloatArray:
            return left @ _rhs(plant, tf)

        for tf in _bracket_roots(lambda x: float(consistency(np.array([x]))[0]), grid, consistency(grid)):
            Ap = pinv @ _rhs(plant, np.array([tf]))[:, 0]
            c = _theta_weights(tm, np.array([tf]))[:, 0]
            if abs(c @ null) < 1e-12 * np.linalg.norm(c):
                continue
            lam = (2.0 * M * d + fc * tf**2 - c @ Ap) / (c @ null)
            designs.append(_make(plant, d, tm, Ap + lam * null, tf))
    designs.sort(key=lambda x: x.Tc)
    return designs


def _bracket_roots(f, grid: FloatArray, values: FloatArray) -> list[float]:
    """Roots of ``f`` from samples ``values`` on ``grid``, polished by Brent's method.

    Sign changes are bracketed directly; a sample closer to zero than both neighbours (a possible pair
    of roots between grid points) is refined by a bounded minimisation of ``|f|`` first.
    """
    eps = np.finfo(float).eps
    roots: list[float] = []

    def polish(a: float, b: float) -> None:
        fa, fb = f(a), f(b)
        if fa == 0.0:
            roots.append(a)
        elif fa * fb < 0.0:
            roots.append(brentq(f, a, b, xtol=1e-15, rtol=4.0 * eps, maxiter=200))

    s = np.sign(values)
    for i in range(len(grid) - 1):
        if s[i] * s[i + 1] <= 0.0:
            polish(float(grid[i]), float(grid[i + 1]))
        elif 0 < i and s[i - 1] == s[i] and abs(values[i]) < min(abs(values[i - 1]), abs(values[i + 1])):
            a, b = float(grid[i - 1]), float(grid[i + 1])
            m = minimize_scalar(lambda x, sg=s[i]: sg * f(x), bounds=(a, b), method="bounded",
                                options={"xatol": 1e-14})
            if s[i] * f(m.x) < 0.0:
                polish(a, float(m.x))
                polish(float(m.x), b)
    return sorted(set(roots))


def _make(
    plant: FloatingOscillator, d: float, times: PulseTimes, A: FloatArray, Tf: float,
) -> ThreePulseDesign:
    return ThreePulseDesign(plant, float(d), times, (float(A[0]), float(A[1]), float(A[2]), float(A[3])),
                            float(Tf))


def design_three_pulse(
    plant: FloatingOscillator, d: float, times: Sequence[float], *, feasible_only: bool = False,
    tf_max: float | None = None,
) -> ThreePulseDesign:
    """The design with the least coast time ``Tc`` (the paper's optimisation objective, Sec. 4).

    Parameters
    ----------
    plant, d, times, tf_max
        As in :func:`three_pulse_designs`.
    feasible_only : bool
        Take the least-``Tc`` design that satisfies the bounds of Sec. 5 (:func:`pulse_bounds`).

    Raises
    ------
    DesignError
        If no (feasible) design exists in the search window.
    """
    designs = three_pulse_designs(plant, d, times, tf_max)
    if feasible_only:
        designs = [x for x in designs if pulse_bounds(x).feasible]
    if not designs:
        what = "feasible " if feasible_only else ""
        raise DesignError(f"no {what}three-pulse design for d = {d} m, times = {tuple(times)} s, "
                          f"omega = {plant.omega:.6g} rad/s")
    return designs[0]


