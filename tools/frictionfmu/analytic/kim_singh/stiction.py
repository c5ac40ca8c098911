"""Stiction-aware four-switch-time pulse profile, Kim & Singh (2005), Sec. 7-8 (Eq. 44-71, Figs. 10-19).

The plant is the floating oscillator of Sec. 2 (Eq. 1-8)::

    m1 x1'' = u - f + k (x2 - x1),      m2 x2'' = k (x1 - x2),

with static/Coulomb friction ``f`` on mass 1 (Eq. 3). The profile of Fig. 10 is::

    u = A0            on [0, T1)
    u = A0 - A1       on [T1, T2)
    u = A0 - A1 - A2  on [T2, tau)   (= 0 by Eq. 59; mass 1 slides to rest at tau)
    u = 0             on [tau, T3)   (mass 1 stuck at x1s; spring-force compensation replaces the 0)
    u = A3            on [T3, T4)
    u = 0             for t >= T4    (mass 1 coasts to rest at Tf = T4 + Tc)

Sign convention (derived, see notes below): the steps at T1 and T2 are *negative* steps of size A1 and A2,
``u(t) = A0 - A1 H(t - T1) - A2 H(t - T2)`` before tau, so Eq. 59 ``A0 - A1 - A2 = 0`` says that the input
is already zero from T2 on and mass 1 is brought to rest by friction alone. This is the convention of
Eq. 59-62 and 64, which agree with one another; it differs from the three-pulse profile of Sec. 3
(Eq. 11-13), where A2 is a positive step.

This module is an *independent* formulation of the design of Sec. 7: instead of the nested iterations of
Fig. 11 it shoots through the phases in closed form from rest and solves the five boundary conditions
(v1(tau) = 0, theta(Tf) = d, theta'(Tf) = q(Tf) = q'(Tf) = 0) for the five unknowns A0, A1, A3, tau, Tc
with a Newton-type root finder (A2 = A0 - A1 by Eq. 59, x1s = x1(tau) by construction). It also provides
an exact event-driven simulation of the floating oscillator with stick/slip to evaluate any
piecewise-constant input.

Notes on the paper's equations (the text came through a conversion; we derived every one):

* Eq. 44 has its bars misplaced; the stick condition is ``|k (x2 - x1)| <= fs`` on [tau, T3].
* Eq. 46-48, 50-54, 57, 60-62, 64, 66 check out against a first-principles derivation.
* Eq. 63 needs theta'(tau) (the derivative of Eq. 64), not theta(tau).
* Eq. 68 has the wrong sign on its sine term. While mass 1 is stuck, psi = x2 - x1 obeys
  m2 psi'' + k psi = 0, so psi(t) = psi0 cos ws(t - tau) + psi0' sin ws(t - tau) / ws, and the input
  that cancels the spring force k psi on mass 1 is u = -k [psi0 cos ws(t-tau) + psi0' sin ws(t-tau)/ws].
* Eq. 69: with a constant input c the holding force is c + k psi(t), which stays within +-fs iff
  -fs - min(k psi) <= c <= fs - max(k psi). The paper's c = max(u68) = -min(k psi), valid when
  max(u68) - min(u68) < fs, is one admissible choice; we use the centre of the admissible interval,
  c = -(max(k psi) + min(k psi)) / 2, admissible iff the spring-force range is <= 2 fs, which leaves the
  largest margin to breakaway in both directions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import root

from .plant import FloatingOscillator
from .simulation import Mode, Phase, PiecewiseConstantInput, Trajectory, _AffineSinusoid, simulate


# Design: independent shooting formulation of Sec. 7
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StictionDesign:
    """The stiction-aware profile of Fig. 10 and the quantities of Sec. 7.

    Attributes
    ----------
    A : tuple of float
        (A0, A1, A2, A3) [N] in the Sec. 7 convention: levels A0, A0-A1, A0-A1-A2 (= 0), A3.
    tau : float
        Time mass 1 comes to rest [s], T2 < tau < T3.
    x1s : float
        Stuck position of mass 1 [m] (Eq. 66).
    Tc : float
        Coasting time after T4 [s] (Eq. 54); Tf = T4 + Tc.
    psi0, dpsi0 : float
        x2 - x1 [m] and x2' [m/s] at tau (Eq. 56-57).
    eta0, deta0 : float
        x2 - x1 [m] and x2' [m/s] at T3 (Eq. 45, 48).
    spring_force_min, spring_force_max : float
        Extremes of the signed spring force k (x2 - x1) [N] over [tau, T3] (exact).
    residual_norm : float
        Max-norm of the scaled boundary-condition residuals at the solution.
    n_solutions, n_valid : int
        Distinct solutions of the boundary conditions found by the global search, and how many of them
        are physically valid profiles.
    """

    plant: FloatingOscillator
    d: float
    T: tuple[float, float, float, float]
    A: tuple[float, float, float, float]
    tau: float
    x1s: float
    Tc: float
    psi0: float
    dpsi0: float
    eta0: float
    deta0: float
    spring_force_min: float
    spring_force_max: float
    residual_norm: float = field(default=0.0)
    n_solutions: int = field(default=1)
    n_valid: int = field(default=1)

    @property
    def Tf(self) -> float:
        """Final time T4 + Tc [s]."""
        return self.T[3] + self.Tc

    @property
    def peak_spring_force(self) -> float:
        """max |k (x2 - x1)| over [tau, T3] [N], the left side of Eq. 44."""
        return max(abs(self.spring_force_min), abs(self.spring_force_max))

    @property
    def needs_compensation(self) -> bool:
        """True if Eq. 44, |k (x2 - x1)| <= fs on [tau, T3], is violated."""
        return self.peak_spring_force > self.plant.fs

    @property
    def constant_compensation(self) -> float:
        """Eq. 69 level [N]: centre of the admissible interval, -(max + min of k (x2-x1))/2."""
        return -0.5 * (self.spring_force_max + self.spring_force_min)

    @property
    def constant_compensation_feasible(self) -> bool:
        """The constant input keeps |u + k (x2-x1)| <= fs iff the spring-force range is <= 2 fs."""
        return self.spring_force_max - self.spring_force_min <= 2.0 * self.plant.fs

    def psi(self, t: float) -> float:
        """x2 - x1 [m] at time t in [tau, T3] while mass 1 is stuck (Eq. 55, solution used in Eq. 68)."""
        ws = self.plant.omega_s
        s = t - self.tau
        return self.psi0 * math.cos(ws * s) + self.dpsi0 * math.sin(ws * s) / ws


def _slip(p: FloatingOscillator, z: tuple, F, h) -> tuple:
    """Closed-form slip phase in modal coordinates z = (theta, theta', q, q') under net force F (Eq. 7).

    Works elementwise on numpy arrays (broadcasting), so a whole grid of candidate designs is shot at once.
    """
    M, w = p.total_mass, p.omega
    th, dth, q, dq = z
    c, s = np.cos(w * h), np.sin(w * h)
    Q = q + F / (M * w * w)
    return (
        th + dth * h + F * h * h / (2 * M),
        dth + F * h / M,
        Q * c + dq * s / w - F / (M * w * w),
        -Q * w * s + dq * c,
    )


def _shoot(
    p: FloatingOscillator, d: float, T: Sequence[float], A0, A1, A3, tau, Tc
) -> tuple[np.ndarray, dict]:
    """Propagate the Fig. 10 profile from rest under the design assumptions; return scaled BC residuals.

    Assumptions: mass 1 slides forward on (0, tau) and (T3, Tf), is stuck on [tau, T3]. Residuals
    (dimensionless): v1(tau) T4/d, (theta(Tf) - d)/d, theta'(Tf) T4/d, q(Tf)/d, q'(Tf) T4/d.
    Arguments may be numpy arrays of a common shape; the residual array then has that shape plus (5,).
    """
    T1, T2, T3, T4 = T
    M, r = p.total_mass, p.m2 / p.m1
    zero = 0.0 * (A0 + A1 + A3 + tau + Tc)
    z = (zero, zero, zero, zero)
    z = _slip(p, z, A0 - p.fc, T1)
    z = _slip(p, z, A0 - A1 - p.fc, T2 - T1)
    z = _slip(p, z, -p.fc + zero, tau - T2)  # A0 - A1 - A2 = 0 (Eq. 59)
    th, dth, q, dq = z
    v1 = dth - r * dq
    x1 = th - r * q
    psi0, dpsi0 = q * M / p.m1, dth + dq  # x2 - x1 and x2' at tau (Eq. 56, 58)
    ws = p.omega_s
    h = T3 - tau
    eta0 = psi0 * np.cos(ws * h) + dpsi0 * np.sin(ws * h) / ws  # stuck phase, Eq. 55 forward
    deta0 = -psi0 * ws * np.sin(ws * h) + dpsi0 * np.cos(ws * h)
    # state at T3: x1 = x1s, v1 = 0, x2 = x1s + eta0, v2 = deta0 (Eq. 45, 50-51)
    z3 = (x1 + p.m2 / M * eta0, p.m2 / M * deta0, p.m1 / M * eta0, p.m1 / M * deta0)
    z4 = _slip(p, z3, A3 - p.fc, T4 - T3)
    zf = _slip(p, z4, -p.fc + zero, Tc)
    res = np.stack([v1 * T4 / d, (zf[0] - d) / d, zf[1] * T4 / d, zf[2] / d, zf[3] * T4 / d], axis=-1)
    info = {"x1s": x1, "psi0": psi0, "dpsi0": dpsi0, "eta0": eta0, "deta0": deta0}
    return res, info


def _linear_amplitudes(p: FloatingOscillator, d: float, T: Sequence[float], tau, Tc) -> tuple:
    """For fixed (tau, Tc) the residuals are affine in (A0, A1, A3): least-squares amplitudes and residual."""
    zero = 0.0 * (tau + Tc)
    r0 = _shoot(p, d, T, zero, zero, zero, tau, Tc)[0]
    cols = [_shoot(p, d, T, *(zero + e for e in unit), tau, Tc)[0] - r0 for unit in np.eye(3)]
    J = np.stack(cols, axis=-1)  # (..., 5, 3)
    Jt = np.swapaxes(J, -1, -2)
    A = np.linalg.solve(Jt @ J, -(Jt @ r0[..., None]))[..., 0]
    resid = np.linalg.norm((J @ A[..., None])[..., 0] + r0, axis=-1)
    return A, resid


def _feasibility(p: FloatingOscillator, d: float, T: Sequence[float], x: np.ndarray) -> list[str]:
    """Reasons a solution of the boundary conditions is not a valid Fig. 10 profile (empty if valid)."""
    T1, T2, T3, T4 = T
    A0, A1, A3, tau, Tc = (float(v) for v in x)
    _, info = _shoot(p, d, T, A0, A1, A3, tau, Tc)
    bad = []
    if not T2 < tau < T3:
        bad.append(f"tau = {tau:.6g} s outside (T2, T3) = ({T2}, {T3}) s")
    if not Tc > 0:
        bad.append(f"Tc = {Tc:.6g} s <= 0")
    if not A0 > p.fs:
        bad.append(f"A0 = {A0:.6g} N <= fs = {p.fs} N (mass 1 does not break away)")
    for name, lev in (("A0", A0), ("A0-A1", A0 - A1), ("A3", A3)):
        if abs(lev) > p.u_max:
            bad.append(f"level {name} = {lev:.6g} N above u_max = {p.u_max} N")
    if not A3 + p.k * float(info["eta0"]) > p.fs:
        bad.append(f"A3 + k eta0 = {A3 + p.k * float(info['eta0']):.6g} N <= fs: no breakaway at T3")
    if bad:
        return bad
    # v1 > 0 inside both sliding intervals: v1 is monotone between its critical points, so checking the
    # interior critical points and the inner phase boundaries is exact.
    x1s, eta0, deta0 = float(info["x1s"]), float(info["eta0"]), float(info["deta0"])
    Tf = T4 + Tc
    for start, pieces in (
        ((0.0, 0.0, 0.0, 0.0), ((0.0, T1, A0), (T1, T2, A0 - A1), (T2, tau, 0.0))),
        ((x1s, 0.0, x1s + eta0, deta0), ((T3, T4, A3), (T4, Tf, 0.0))),
    ):
        state, t_stop = start, pieces[-1][1]
        for ta, tb, lev in pieces:
            ph = Phase(p, ta, tb, Mode.SLIDING_FORWARD, lev, state)
            g, h = ph.velocity1(), tb - ta
            eps = 1e-12 * t_stop
            pts = [s for s in g.critical_points(h) if eps < s < h - eps] + ([h] if tb < t_stop else [])
            if pts and min(g(s) for s in pts) <= 0.0:
                bad.append(f"v1 reaches zero on ({ta:.6g}, {tb:.6g}) s before {t_stop:.6g} s")
            state = ph.state(tb)
    return bad


def design_stiction_profile(
    plant: FloatingOscillator,
    d: float,
    T1: float,
    T2: float,
    T3: float,
    T4: float,
    n_tau: int = 80,
    n_tc: int = 160,
) -> StictionDesign:
    """Design the stiction-aware profile of Kim & Singh (2005) Sec. 7 by shooting on the boundary conditions.

    Unknowns A0, A1, A3 [N], tau [s], Tc [s]; A2 = A0 - A1 (Eq. 59). The five residuals are
    v1(tau) = 0 (Eq. 63) and, at Tf = T4 + Tc, theta = d, theta' = 0 (Eq. 49, 54), q = q' = 0 (Eq. 52-53),
    with every phase propagated in closed form (mass 1 sliding forward on (0, tau) and (T3, Tf), stuck on
    [tau, T3]). For fixed (tau, Tc) the residuals are affine in the amplitudes, so a grid over
    tau in (T2, T3) and Tc (geometric, 1e-4 s to u_max T4/fc) gives least-squares amplitudes and a residual
    landscape; each local minimum is polished with ``scipy.optimize.root`` (MINPACK hybrd) on all five
    unknowns. Of the converged solutions the physically valid ones are kept (tau in (T2, T3), A0 > fs,
    levels within u_max, v1 > 0 inside both sliding intervals, breakaway at T3); the one with the shortest
    Tf is returned.

    Parameters
    ----------
    plant : FloatingOscillator
    d : float
        Commanded displacement [m], > 0.
    T1, T2, T3, T4 : float
        Switch times [s], 0 < T1 < T2 < T3 < T4.
    n_tau, n_tc : int
        Grid sizes of the global search.

    Returns
    -------
    StictionDesign

    Raises
    ------
    ValueError
        Bad inputs, or no valid solution (the message lists the reasons for the best candidates).
    """
    T = (T1, T2, T3, T4)
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"d = {d} m must be finite and > 0")
    if not (all(math.isfinite(t) for t in T) and 0 < T1 < T2 < T3 < T4):
        raise ValueError(f"switch times must satisfy 0 < T1 < T2 < T3 < T4, got {T}")
    p = plant
    tc_max = p.u_max * T4 / p.fc if math.isfinite(p.u_max) else 50.0 * T4
    taus = np.linspace(T2, T3, n_tau + 2)[1:-1]
    tcs = np.geomspace(1e-4, max(tc_max, 1e-3), n_tc)
    TAU, TC = np.meshgrid(taus, tcs, indexing="ij")
    A, N = _linear_amplitudes(p, d, T, TAU, TC)
    # local minima of the residual landscape (3x3 neighbourhood), best first
    pad = np.pad(N, 1, constant_values=np.inf)
    neigh = np.min(
        [
            pad[1 + di : N.shape[0] + 1 + di, 1 + dj : N.shape[1] + 1 + dj]
            for di in (-1, 0, 1)
            for dj in (-1, 0, 1)
            if (di, dj) != (0, 0)
        ],
        axis=0,
    )
    idx = np.argwhere(N <= neigh)
    idx = idx[np.argsort(N[idx[:, 0], idx[:, 1]])][:24]
    found: list[np.ndarray] = []
    reasons: list[str] = []
    for i, j in idx:
        x0 = np.array([*A[i, j], TAU[i, j], TC[i, j]])
        scale = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)
        sol = root(
            lambda y, s=scale: _shoot(p, d, T, *(y * s))[0],
            x0 / scale,
            method="hybr",
            options={"xtol": 1e-14, "maxfev": 2000},
        )
        x = sol.x * scale
        if np.max(np.abs(_shoot(p, d, T, *x)[0])) > 1e-10:
            continue
        if any(np.allclose(x, f, rtol=1e-8, atol=0) for f in found):
            continue
        found.append(x)
    valid = []
    for x in found:
        bad = _feasibility(p, d, T, x)
        if bad:
            reasons.append(f"tau = {x[3]:.6g} s, Tc = {x[4]:.6g} s: " + "; ".join(bad))
        else:
            valid.append(x)
    if not valid:
        raise ValueError(f"no valid stiction-aware profile for d = {d} m, T = {T} s: " + " | ".join(reasons))
    x = min(valid, key=lambda v: v[4])
    A0, A1, A3, tau, Tc = (float(v) for v in x)
    res, info = _shoot(p, d, T, A0, A1, A3, tau, Tc)
    # spring force extremes over [tau, T3]: k psi(t) = k R cos(ws s - phi), s = t - tau
    ws = p.omega_s
    psi0, dpsi0 = float(info["psi0"]), float(info["dpsi0"])
    R, phi = math.hypot(psi0, dpsi0 / ws), math.atan2(dpsi0 / ws, psi0)
    h = T3 - tau
    cand = [0.0, h] + [
        s for n in range(-1, int(ws * h / math.pi) + 3) if 0.0 < (s := (phi + n * math.pi) / ws) < h
    ]
    vals = [p.k * R * math.cos(ws * s - phi) for s in cand]
    return StictionDesign(
        plant=p,
        d=d,
        T=T,
        A=(A0, A1, A0 - A1, A3),
        tau=tau,
        x1s=float(info["x1s"]),
        Tc=Tc,
        psi0=psi0,
        dpsi0=dpsi0,
        eta0=float(info["eta0"]),
        deta0=float(info["deta0"]),
        spring_force_min=min(vals),
        spring_force_max=max(vals),
        residual_norm=float(np.max(np.abs(res))),
        n_solutions=len(found),
        n_valid=len(valid),
    )


def stiction_profile(
    design: StictionDesign, compensation: str = "none", Ts: float = 1e-3
) -> PiecewiseConstantInput:
    """The input of Fig. 10 / Fig. 12 as a piecewise-constant signal.

    Parameters
    ----------
    design : StictionDesign
    compensation : {"none", "sampled", "constant"}
        Input on [tau, T3): 0; Eq. 68 (corrected sign) sampled at tau + n Ts and held; Eq. 69 at the
        centre of the admissible interval.
    Ts : float
        Sampling period of the Eq. 68 compensation [s].

    Returns
    -------
    PiecewiseConstantInput
    """
    T1, T2, T3, T4 = design.T
    A0, A1, A2, A3 = design.A
    breaks = [0.0, T1, T2]
    levels = [A0, A0 - A1, A0 - A1 - A2]
    if compensation == "none":
        pass
    elif compensation == "constant":
        breaks.append(design.tau)
        levels.append(design.constant_compensation)
    elif compensation == "sampled":
        if not Ts > 0:
            raise ValueError(f"Ts = {Ts} s must be > 0")
        n = 0
        while (tn := design.tau + n * Ts) < T3:
            breaks.append(tn)
            levels.append(-design.plant.k * design.psi(tn))
            n += 1
    else:
        raise ValueError(f"compensation must be 'none', 'sampled' or 'constant', got {compensation!r}")
    breaks += [T3, T4]
    levels += [A3, 0.0]
    return PiecewiseConstantInput(tuple(breaks), tuple(levels))


# ----------------------------------------------------------------------------------------------------------
# Evaluation
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ProfileEvaluation:
    """Figures of merit of a simulated profile.

    Attributes
    ----------
    x1_final : float
        Rest position of mass 1 after the final stop [m]; mass 2 oscillates about it (undamped).
    x1_error : float
        x1_final - d [m].
    residual_vibration : float
        Amplitude of the oscillation of mass 2 about x1_final after the final stop [m].
    x2_error_max : float
        sup |x2(t) - d| after the final stop, = |x1_error| + residual_vibration [m].
    t_rest : float
        Time mass 1 comes to rest for good [s].
    v1_min : float
        Minimum velocity of mass 1 over the whole response [m/s].
    velocity_reversal : bool
        True if mass 1 ever slides backward.
    spring_force_max_tau_T3 : float
        max |k (x2 - x1)| [N] over [tau, T3] of the design, from the simulated response (any mode).
    holding_force_max : float
        max |u + k (x2 - x1)| [N] over the stuck phases inside [tau, T3]: the force friction must supply
        to hold mass 1 (0 if mass 1 never sticks there).
    trajectory : Trajectory
    """

    x1_final: float
    x1_error: float
    residual_vibration: float
    x2_error_max: float
    t_rest: float
    v1_min: float
    velocity_reversal: bool
    spring_force_max_tau_T3: float
    holding_force_max: float
    trajectory: Trajectory


def evaluate_profile(
    design: StictionDesign, u: PiecewiseConstantInput, t_end: float | None = None
) -> ProfileEvaluation:
    """Simulate ``u`` on the design's plant exactly and measure final error, residual vibration, reversal.

    Parameters
    ----------
    design : StictionDesign
        Gives the plant, d, tau and T3.
    u : PiecewiseConstantInput
        Input [N], usually from :func:`stiction_profile`.
    t_end : float, optional
        End of the simulation [s]; default Tf + 2 s. Mass 1 must be stuck for good at t_end.

    Returns
    -------
    ProfileEvaluation
    """
    p = design.plant
    t_end = design.Tf + 2.0 if t_end is None else t_end
    tr = simulate(p, u, t_end)
    last = tr.phases[-1]
    x1, _, x2, v2 = last.state(t_end)
    R = math.hypot(x2 - x1, v2 / p.omega_s)
    if last.mode != Mode.STUCK or u(t_end) != 0.0 or p.k * R > p.fs:
        raise RuntimeError(f"mass 1 not at rest for good at t_end = {t_end} s (mode {last.mode.name})")
    t_rest = last.t0
    for ph in reversed(tr.phases):
        if ph.mode != Mode.STUCK:
            break
        t_rest = ph.t0
    v1_min = tr.velocity1_extrema()[0]
    fmin, fmax = tr.spring_force_extrema(design.tau, design.T[2])
    hold = 0.0
    for ph in tr.phases:
        a, b = max(design.tau, ph.t0), min(design.T[2], ph.t1)
        if b <= a or ph.mode != Mode.STUCK:
            continue
        g = ph.spring_force()
        mn, mx = _AffineSinusoid(g.a + ph.u, g.b, g.C, g.D, g.w).extrema(a - ph.t0, b - ph.t0)
        hold = max(hold, abs(mn), abs(mx))
    return ProfileEvaluation(
        x1_final=x1,
        x1_error=x1 - design.d,
        residual_vibration=R,
        x2_error_max=abs(x1 - design.d) + R,
        t_rest=t_rest,
        v1_min=v1_min,
        velocity_reversal=any(ph.mode == Mode.SLIDING_BACKWARD for ph in tr.phases),
        spring_force_max_tau_T3=max(abs(fmin), abs(fmax)),
        holding_force_max=hold,
        trajectory=tr,
    )
