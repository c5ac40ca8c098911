"""Exact event-driven simulation of the floating oscillator with stick/slip (Kim & Singh 2005, Eq. 1-8):
closed-form phases, modes, piecewise-constant inputs."""

from __future__ import annotations

import enum
import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .plant import FloatingOscillator


# Closed-form pieces
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _AffineSinusoid:
    """g(s) = a + b s + C cos(w s) + D sin(w s) on local time s >= 0."""

    a: float
    b: float
    C: float
    D: float
    w: float

    def __call__(self, s: float) -> float:
        return self.a + self.b * s + self.C * math.cos(self.w * s) + self.D * math.sin(self.w * s)

    def critical_points(self, h: float) -> list[float]:
        """All s in (0, h) with g'(s) = b + w (D cos ws - C sin ws) = 0, ascending."""
        R = math.hypot(self.C, self.D)
        if R == 0.0 or h <= 0.0:
            return []
        # D cos x - C sin x = R cos(x + beta), beta = atan2(C, D)
        rho = -self.b / (self.w * R)
        if abs(rho) > 1.0:
            return []
        alpha = math.acos(rho)
        beta = math.atan2(self.C, self.D)
        period = 2.0 * math.pi / self.w
        out: list[float] = []
        for x0 in (alpha - beta, -alpha - beta):
            s0 = x0 / self.w
            n = math.ceil(-s0 / period)
            s = s0 + n * period
            while s < h:
                if s > 0.0:
                    out.append(s)
                s += period
        return sorted(out)

    def extrema(self, s0: float, s1: float) -> tuple[float, float]:
        """(min, max) of g over [s0, s1], exact up to round-off (endpoints and interior critical points)."""
        pts = [s0, s1] + [s0 + c for c in _shift(self, s0).critical_points(s1 - s0)]
        vals = [self(s) for s in pts]
        return min(vals), max(vals)

    def first_event(self, h: float, strict: bool) -> float | None:
        """First s in [0, h] where g reaches 0 from below (``g >= 0``, or ``g > 0`` if strict), else None.

        g is monotone between consecutive critical points, so each sign change is bracketed exactly and
        located with Brent's method to ~1e-15 s.
        """
        pts = [0.0, *self.critical_points(h), h]
        vals = [self(s) for s in pts]

        def hit(v: float) -> bool:
            return v > 0.0 if strict else v >= 0.0

        for i in range(1, len(pts)):
            if hit(vals[i]):
                if vals[i - 1] < 0.0:
                    return float(brentq(self, pts[i - 1], pts[i], xtol=1e-16, rtol=4 * np.finfo(float).eps))
                return pts[i - 1]
        return None


def _shift(g: _AffineSinusoid, s0: float) -> _AffineSinusoid:
    """g(s0 + s) as an affine sinusoid in s."""
    c, s = math.cos(g.w * s0), math.sin(g.w * s0)
    return _AffineSinusoid(g.a + g.b * s0, g.b, g.C * c + g.D * s, g.D * c - g.C * s, g.w)


class Mode(enum.IntEnum):
    """Stick/slip mode of mass 1 (Eq. 3)."""

    SLIDING_BACKWARD = -1
    STUCK = 0
    SLIDING_FORWARD = 1


@dataclass(frozen=True)
class Phase:
    """One interval [t0, t1] of constant input and constant friction mode, propagated in closed form.

    Sliding (Eq. 7): rigid mode theta = (m1 x1 + m2 x2)/(m1+m2) and flexible mode q = m1 (x2-x1)/(m1+m2)
    under the constant net force F = u - fc sgn(v1). Stuck: x1 fixed, psi = x2 - x1 with m2 psi'' + k psi = 0.
    """

    plant: FloatingOscillator
    t0: float
    t1: float
    mode: Mode
    u: float
    state0: tuple[float, float, float, float]  # x1 [m], v1 [m/s], x2 [m], v2 [m/s] at t0

    def _modal(self) -> tuple[float, float, float, float, float]:
        p = self.plant
        x1, v1, x2, v2 = self.state0
        M = p.total_mass
        th, dth = (p.m1 * x1 + p.m2 * x2) / M, (p.m1 * v1 + p.m2 * v2) / M
        q, dq = p.m1 * (x2 - x1) / M, p.m1 * (v2 - v1) / M
        F = self.u - self.mode * p.fc
        return th, dth, q, dq, F

    def state(self, t: float) -> tuple[float, float, float, float]:
        """(x1, v1, x2, v2) at absolute time t in [t0, t1]."""
        p, s = self.plant, t - self.t0
        x1, _, x2, v2 = self.state0
        if self.mode == Mode.STUCK:
            ws = p.omega_s
            psi, dpsi = x2 - x1, v2
            c, sn = math.cos(ws * s), math.sin(ws * s)
            return x1, 0.0, x1 + psi * c + dpsi * sn / ws, -psi * ws * sn + dpsi * c
        th, dth, q, dq, F = self._modal()
        M, w = p.total_mass, p.omega
        c, sn = math.cos(w * s), math.sin(w * s)
        Q = q + F / (M * w * w)
        th1, dth1 = th + dth * s + F * s * s / (2 * M), dth + F * s / M
        q1 = Q * c + dq * sn / w - F / (M * w * w)
        dq1 = -Q * w * sn + dq * c
        r = p.m2 / p.m1
        return th1 - r * q1, dth1 - r * dq1, th1 + q1, dth1 + dq1

    def velocity1(self) -> _AffineSinusoid:
        """v1 [m/s] as a function of local time t - t0."""
        p = self.plant
        if self.mode == Mode.STUCK:
            return _AffineSinusoid(0.0, 0.0, 0.0, 0.0, p.omega_s)
        _, dth, q, dq, F = self._modal()
        M, w, r = p.total_mass, p.omega, p.m2 / p.m1
        Q = q + F / (M * w * w)
        return _AffineSinusoid(dth, F / M, -r * dq, r * w * Q, w)

    def spring_force(self) -> _AffineSinusoid:
        """Spring force on mass 1, k (x2 - x1) [N], as a function of local time t - t0."""
        p = self.plant
        x1, _, x2, v2 = self.state0
        if self.mode == Mode.STUCK:
            return _AffineSinusoid(0.0, 0.0, p.k * (x2 - x1), p.k * v2 / p.omega_s, p.omega_s)
        _, _, q, dq, F = self._modal()
        M, w = p.total_mass, p.omega
        Q = q + F / (M * w * w)
        g = p.k * M / p.m1  # k (x2 - x1) = k (M/m1) q
        return _AffineSinusoid(-g * F / (M * w * w), 0.0, g * Q, g * dq / w, w)


# ----------------------------------------------------------------------------------------------------------
# Inputs
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PiecewiseConstantInput:
    """u(t) = levels[i] on [breaks[i], breaks[i+1]); the last level holds for ever; u = 0 before breaks[0].

    Parameters
    ----------
    breaks : sequence of float
        Strictly increasing switch times [s], ``breaks[0] >= 0``.
    levels : sequence of float
        Input levels [N], one per break.
    """

    breaks: tuple[float, ...]
    levels: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.breaks) != len(self.levels) or not self.breaks:
            raise ValueError("breaks and levels must be non-empty and of equal length")
        if any(b1 <= b0 for b0, b1 in zip(self.breaks, self.breaks[1:], strict=False)):
            raise ValueError(f"breaks must be strictly increasing, got {self.breaks}")

    def __call__(self, t: float) -> float:
        """Input u(t) [N]."""
        i = int(np.searchsorted(self.breaks, t, side="right")) - 1
        return 0.0 if i < 0 else self.levels[i]


# ----------------------------------------------------------------------------------------------------------
# Exact simulation with stick/slip
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trajectory:
    """Piecewise closed-form response: a list of phases covering [0, t_end]."""

    plant: FloatingOscillator
    phases: tuple[Phase, ...]

    @property
    def t_end(self) -> float:
        """End of the simulated interval [s]."""
        return self.phases[-1].t1

    def state(self, t: float) -> tuple[float, float, float, float]:
        """(x1, v1, x2, v2) at time t [s]."""
        for ph in self.phases:
            if t <= ph.t1:
                return ph.state(max(t, ph.t0))
        return self.phases[-1].state(self.t_end)

    def sample(self, t: np.ndarray) -> np.ndarray:
        """States at the times t, shape (len(t), 4): columns x1, v1, x2, v2."""
        return np.array([self.state(float(ti)) for ti in t])

    def _extrema(self, which: str, ta: float, tb: float) -> tuple[float, float]:
        lo, hi = math.inf, -math.inf
        for ph in self.phases:
            a, b = max(ta, ph.t0), min(tb, ph.t1)
            if b < a:
                continue
            g = ph.velocity1() if which == "v1" else ph.spring_force()
            mn, mx = g.extrema(a - ph.t0, b - ph.t0)
            lo, hi = min(lo, mn), max(hi, mx)
        return lo, hi

    def velocity1_extrema(self, ta: float = 0.0, tb: float = math.inf) -> tuple[float, float]:
        """Exact (min, max) of v1 [m/s] over [ta, tb]."""
        return self._extrema("v1", ta, tb)

    def spring_force_extrema(self, ta: float = 0.0, tb: float = math.inf) -> tuple[float, float]:
        """Exact (min, max) of the spring force k (x2 - x1) [N] over [ta, tb]."""
        return self._extrema("spring", ta, tb)

    def modes(self) -> list[tuple[float, Mode]]:
        """(start time, mode) of every phase where the mode changes."""
        out: list[tuple[float, Mode]] = []
        for ph in self.phases:
            if not out or out[-1][1] != ph.mode:
                out.append((ph.t0, ph.mode))
        return out


def _mode_at_rest(p: FloatingOscillator, u: float, x1: float, x2: float) -> Mode:
    """Eq. 3 at v1 = 0: stuck while the holding force u_s = u + k (x2 - x1) is within fs (Eq. 4)."""
    us = u + p.k * (x2 - x1)
    if abs(us) <= p.fs:
        return Mode.STUCK
    return Mode.SLIDING_FORWARD if us > 0 else Mode.SLIDING_BACKWARD


def simulate(
    plant: FloatingOscillator,
    u: PiecewiseConstantInput,
    t_end: float,
    state0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    max_events: int = 100000,
) -> Trajectory:
    """Exact event-driven response of the floating oscillator with stick/slip to a piecewise-constant input.

    Between events each phase is propagated in closed form (modal solution while sliding, single-mass
    oscillator while stuck). Events are the input switches, v1 = 0 while sliding, and |u_s| = fs while
    stuck; the last two are bracketed between the analytically known extrema of the event function and
    located with Brent's method. At v1 = 0 the mode is re-decided with Eq. 3.

    Parameters
    ----------
    plant : FloatingOscillator
    u : PiecewiseConstantInput
        Input force [N].
    t_end : float
        End time [s].
    state0 : tuple of float
        Initial (x1 [m], v1 [m/s], x2 [m], v2 [m/s]).
    max_events : int
        Guard against Zeno behaviour.

    Returns
    -------
    Trajectory
    """
    p = plant
    grid = sorted({0.0, t_end, *(b for b in u.breaks if 0.0 < b < t_end)})
    x1, v1, x2, v2 = state0
    mode = _mode_at_rest(p, u(0.0), x1, x2) if v1 == 0.0 else Mode(int(np.sign(v1)))
    phases: list[Phase] = []
    t = 0.0
    events = 0
    for ta, tb in itertools.pairwise(grid):
        level = u(ta)
        t = ta
        if mode == Mode.STUCK or v1 == 0.0:
            mode = _mode_at_rest(p, level, x1, x2)
            v1 = 0.0
        while t < tb:
            events += 1
            if events > max_events:
                raise RuntimeError(f"more than {max_events} events before t = {t} s")
            ph = Phase(p, t, tb, mode, level, (x1, v1, x2, v2))
            h = tb - t
            if mode == Mode.STUCK:
                g = ph.spring_force()
                up = _AffineSinusoid(g.a + level - p.fs, g.b, g.C, g.D, g.w)
                dn = _AffineSinusoid(-g.a - level - p.fs, -g.b, -g.C, -g.D, g.w)
                s_up, s_dn = up.first_event(h, strict=True), dn.first_event(h, strict=True)
                cands = [
                    (s, m)
                    for s, m in ((s_up, Mode.SLIDING_FORWARD), (s_dn, Mode.SLIDING_BACKWARD))
                    if s is not None
                ]
                if not cands:
                    phases.append(ph)
                    x1, v1, x2, v2 = ph.state(tb)
                    t = tb
                    continue
                s, new_mode = min(cands)
                te = t + s
                phases.append(Phase(p, t, te, mode, level, (x1, v1, x2, v2)))
                x1, v1, x2, v2 = ph.state(te)
                v1 = 0.0
                mode, t = new_mode, te
            else:
                g = ph.velocity1()
                sgn = float(mode)
                ev = _AffineSinusoid(-sgn * g.a, -sgn * g.b, -sgn * g.C, -sgn * g.D, g.w).first_event(
                    h, strict=False
                )
                if ev is None or ev >= h:
                    phases.append(ph)
                    x1, v1, x2, v2 = ph.state(tb)
                    t = tb
                    if ev is not None:  # came to rest exactly at the switch
                        v1 = 0.0
                        mode = Mode.STUCK
                    continue
                te = t + ev
                phases.append(Phase(p, t, te, mode, level, (x1, v1, x2, v2)))
                x1, _, x2, v2 = ph.state(te)
                v1 = 0.0
                mode, t = _mode_at_rest(p, level, x1, x2), te
    return Trajectory(p, tuple(ph for ph in phases if ph.t1 > ph.t0 or len(phases) == 1))


