"""Analytic results of Kim & Singh (2005), three-pulse pulse-amplitude control under Coulomb friction.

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
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq, minimize_scalar

FloatArray = NDArray[np.float64]

__all__ = [
    "FIG6_TIMES",
    "MAIN_TIMES",
    "TABLE1",
    "DesignError",
    "DisplacementBounds",
    "DisplacementMap",
    "FloatingOscillator",
    "FrequencyMap",
    "IterationFailureBand",
    "PulseBounds",
    "PulseTimes",
    "Response",
    "ThreePulseDesign",
    "amplitudes_for_final_time",
    "design_three_pulse",
    "displacement_bounds",
    "displacement_map",
    "eq26_condition",
    "eq26_determinant",
    "eq26_matrix",
    "frequency_map",
    "iteration_failure_band",
    "mass1_velocity_minimum",
    "mass_ratio_bound",
    "paper_contraction",
    "paper_iteration_map",
    "pulse_bounds",
    "response",
    "rigid_final_position",
    "sinc_minimum",
    "singular_frequencies",
    "three_pulse_designs",
    "zero_placement_matrix",
]


class DesignError(ValueError):
    """No three-pulse design exists (in the search window) for the requested move."""


@dataclass(frozen=True)
class FloatingOscillator:
    """Floating oscillator with friction on mass 1 (Fig. 1, Eq. 1-2; Table 1).

    Parameters
    ----------
    m1, m2 : float
        Masses [kg]; mass 1 carries the input and the friction.
    k : float
        Spring constant [N/m].
    fc, fs : float
        Coulomb and static friction [N], ``0 < fc <= fs``.
    u_max : float
        Peak input ``u_p`` of Eq. 27 [N].
    """

    m1: float
    m2: float
    k: float
    fc: float
    fs: float
    u_max: float

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "k", "fc", "u_max"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r}, allowed 0 < {name} < inf")
        if not (math.isfinite(self.fs) and self.fs >= self.fc):
            raise ValueError(f"fs = {self.fs!r} N, allowed fc = {self.fc} N <= fs < inf")

    @classmethod
    def from_omega(
        cls, omega: float, m1: float = 80.0, m2: float = 100.0, fc: float = 111.0, fs: float = 137.0,
        u_max: float = 1000.0,
    ) -> FloatingOscillator:
        """Plant with natural frequency ``omega`` [rad/s]: ``k = omega^2 m1 m2 / (m1 + m2)`` (Eq. 8)."""
        return cls(m1, m2, omega * omega * m1 * m2 / (m1 + m2), fc, fs, u_max)

    def with_omega(self, omega: float) -> FloatingOscillator:
        """The same masses and friction with the spring retuned to ``omega`` [rad/s] (Fig. 7)."""
        return FloatingOscillator.from_omega(omega, self.m1, self.m2, self.fc, self.fs, self.u_max)

    @property
    def total_mass(self) -> float:
        """``M = m1 + m2`` [kg]."""
        return self.m1 + self.m2

    @property
    def omega(self) -> float:
        """Flexible-mode frequency ``sqrt(k (m1 + m2) / (m1 m2))`` [rad/s] (Eq. 8)."""
        return math.sqrt(self.k * self.total_mass / (self.m1 * self.m2))


class PulseTimes(NamedTuple):
    """Switching times of the three-pulse profile, ``0 < T1 < T2 < T3`` [s] (Fig. 2)."""

    T1: float
    T2: float
    T3: float


#: Table 1 of the paper: m1 = 80 kg, m2 = 100 kg, omega = 50 rad/s, u_p = 1000 N, fs = 137 N, fc = 111 N.
TABLE1 = FloatingOscillator.from_omega(50.0)
#: Switching times of the main case (Sec. 6, Eq. 42, Fig. 3-5) [s].
MAIN_TIMES = PulseTimes(0.1, 0.2, 0.3)
#: Switching times of Fig. 6 (and, by Eq. 43, of Fig. 7) [s].
FIG6_TIMES = PulseTimes(0.04, 0.08, 0.12)


def _check_times(times: Sequence[float]) -> PulseTimes:
    T1, T2, T3 = (float(x) for x in times)
    if not (all(math.isfinite(x) for x in (T1, T2, T3)) and 0.0 < T1 < T2 < T3):
        raise ValueError(f"T1 = {T1}, T2 = {T2}, T3 = {T3} s, allowed 0 < T1 < T2 < T3 < inf")
    return PulseTimes(T1, T2, T3)


@dataclass(frozen=True)
class ThreePulseDesign:
    """A three-pulse design: amplitudes and final time for the move ``0 -> d``.

    Attributes
    ----------
    plant : FloatingOscillator
    d : float
        Commanded displacement [m].
    times : PulseTimes
        Switching times [s].
    A : tuple of float
        ``(A0, A1, A2, A3)`` [N] (Eq. 11).
    Tf : float
        Final time [s] (Eq. 19).
    """

    plant: FloatingOscillator
    d: float
    times: PulseTimes
    A: tuple[float, float, float, float]
    Tf: float

    @property
    def Tc(self) -> float:
        """Coast time ``Tf - T3`` [s]."""
        return self.Tf - self.times.T3

    @property
    def levels(self) -> tuple[float, float, float]:
        """Applied input on ``[0, T1)``, ``[T1, T2)``, ``[T2, T3)`` [N] (Fig. 2(a))."""
        A0, A1, A2, _ = self.A
        return (A0, A0 - A1, A0 - A1 + A2)

    @property
    def peak_input(self) -> float:
        """``max |u|`` over the profile [N] (Eq. 27)."""
        return max(abs(x) for x in self.levels)

    def steps(self) -> tuple[FloatArray, FloatArray]:
        """Friction-biased input of Eq. 11 as steps: amplitudes ``a_j`` [N] at times ``tau_j`` [s]."""
        A0, A1, A2, A3 = self.A
        fc = self.plant.fc
        T1, T2, T3 = self.times
        return np.array([A0 - fc, -A1, A2, -A3, fc]), np.array([0.0, T1, T2, T3, self.Tf])

    def u(self, t: ArrayLike) -> FloatArray:
        """Input ``u(t)`` [N] of the profile (Fig. 2(a)); 0 before 0 and from ``T3`` on."""
        t = np.asarray(t, dtype=float)
        T1, T2, T3 = self.times
        lv = self.levels
        return np.select([t < 0.0, t < T1, t < T2, t < T3], [0.0, lv[0], lv[1], lv[2]], 0.0)


# ------------------------------------------------------------------------------------------------
# direct formulation: Eq. 13, 14, 15, 19 linear in A for a given Tf; Eq. 16 scalar in Tf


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


# ------------------------------------------------------------------------------------------------
# closed-form response (Eq. 7, 11) and the bounds of Sec. 5 (Eq. 27-41)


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


# ------------------------------------------------------------------------------------------------
# the paper's iteration, for analysis only: Eq. 26 conditioning and the contraction of Sec. 4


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
