"""Exact event-driven reference simulator of Budai & Kovács (2017) Eq. 1 under the sampled P law.

The plant, in SI units::

    m x''(t) + b x'(t) + fc sgn(x'(t)) = u_j = -kp x(t_j),   t in [t_j, t_j + tau),   t_j = j tau,

is piecewise linear: while sliding in direction ``s = sgn(x')`` the net force ``F = u_j - fc s`` is
constant and, with ``beta = b/m`` and ``h = beta (t - t0)``, the closed form is::

    v(t) = v0 e^{-h} + (F/m) (1 - e^{-h}) / beta,
    x(t) = x0 + v0 (1 - e^{-h}) / beta + (F/m) (h - 1 + e^{-h}) / beta^2,

which reaches ``v = 0`` (if the terminal velocity ``F/b`` opposes ``v0``) after
``h* = log1p(-v0 b / F)``, in closed form, so no root finder is needed and event times are exact to
round-off. The stick/slip logic is one state machine with the modes of :class:`Mode`:

* sliding (forward/backward): Coulomb force ``-fc s``; on ``v = 0`` re-evaluate;
* at ``v = 0`` (inside a sample or at a sampling instant): stuck if ``|u_j| <= fc`` (the friction force
  at rest takes any value in ``[-fc, fc]``), otherwise slide in direction ``sgn(u_j)``;
* stuck: the state does not change inside the sample; at every sampling instant the new
  ``u = -kp x`` is compared with ``fc`` (breakaway only if ``|u| > fc``). Stuck at a sampling instant with
  ``|u| <= fc`` (i.e. ``|x| <= fc/kp``) means stuck forever.

The effective-viscous model of Sec. 3.2 (``b -> b_v + b_C``, ``fc = 0``) is the same loop with
``fc = 0``; :func:`simulate_effective_viscous` wraps it.

No FMU knowledge, no plotting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum

import numpy as np
from numpy.typing import NDArray

from ..arrays import FloatArray
from .parameters import EffectiveViscousParameters

#: A velocity zero predicted within this fraction of a step from its end is put at the end.
_SNAP = 1e-12


class Mode(IntEnum):
    """Friction modes of the state machine (values are ``sgn(v)``)."""

    SLIDING_BACKWARD = -1
    STUCK = 0
    SLIDING_FORWARD = 1


class EventKind(StrEnum):
    """Events located by the simulator."""

    REVERSAL = "reversal"  #: v = 0 and the mass moves on in the opposite direction (|u| > fc)
    STICK = "stick"  #: v = 0 and |u| <= fc: the mass stays at rest
    BREAKAWAY = "breakaway"  #: at rest at a sampling instant with |u| > fc: starts sliding
    STOP_AND_GO = "stop_and_go"  #: v = 0 exactly at a sampling instant, continues in the same direction


@dataclass(frozen=True)
class SampledRun:
    """Result of :func:`simulate_sampled_p_control`.

    Attributes
    ----------
    t : ndarray, shape (n+1,)
        Sampling instants ``t_j = j tau``, s.
    x : ndarray, shape (n+1,)
        Position at the sampling instants, rad.
    v : ndarray, shape (n+1,)
        Velocity at the sampling instants, rad/s.
    u : ndarray, shape (n+1,)
        Control ``-kp x_j`` held on ``[t_j, t_j + tau)``, N m.
    mode : ndarray of int, shape (n+1,)
        :class:`Mode` at each sampling instant (after the decision made there).
    events_in_sample : ndarray of int, shape (n,)
        Number of events located in ``(t_j, t_{j+1})`` plus at ``t_j`` itself; ``0`` means the sample is
        a single closed-form slide (or stuck) and Eq. 3 holds over it.
    event_t, event_x : ndarray, shape (k,)
        Times (s) and positions (rad) of the events.
    event_kind : tuple of EventKind, length k
    stuck_forever_at : int or None
        Index ``j`` of the first sampling instant where the mass is at rest with ``|kp x_j| <= fc``.
    m, b, fc, kp, tau : float
        Parameters of the run (SI).
    """

    t: FloatArray
    x: FloatArray
    v: FloatArray
    u: FloatArray
    mode: NDArray[np.int_]
    events_in_sample: NDArray[np.int_]
    event_t: FloatArray
    event_x: FloatArray
    event_kind: tuple[EventKind, ...]
    stuck_forever_at: int | None
    m: float
    b: float
    fc: float
    kp: float
    tau: float

    @property
    def sticking_zone(self) -> float:
        """Half-width ``Delta = fc/kp`` of the sticking zone, rad."""
        return self.fc / self.kp

    @classmethod
    def at_samples(cls, x: FloatArray, v: FloatArray, mode: NDArray[np.int_], events_in_sample: NDArray[np.int_],
                   events: EventLog, stuck_forever_at: int | None, *, m: float, b: float, fc: float, kp: float,
                   tau: float) -> SampledRun:
        """The run whose states at the sampling instants ``t_j = j tau`` are ``x``, ``v`` (the held control
        ``u_j = -kp x_j`` and the instants follow from them)."""
        return cls(t=np.arange(x.size) * tau, x=x, v=v, u=-kp * x, mode=mode, events_in_sample=events_in_sample,
                   event_t=np.asarray(events.t), event_x=np.asarray(events.x), event_kind=tuple(events.kind),
                   stuck_forever_at=stuck_forever_at, m=m, b=b, fc=fc, kp=kp, tau=tau)


@dataclass
class EventLog:
    """The events located so far, in time order: times (s), positions (rad) and kinds."""

    t: list[float] = field(default_factory=list)
    x: list[float] = field(default_factory=list)
    kind: list[EventKind] = field(default_factory=list)

    def add(self, t: float, x: float, kind: EventKind) -> None:
        self.t.append(t)
        self.x.append(x)
        self.kind.append(kind)


def departure_kind(prev_dir: int, s: int) -> EventKind:
    """The event of leaving rest in direction ``s`` after a slide in ``prev_dir`` (0: never slid or stuck)."""
    if prev_dir == 0:
        return EventKind.BREAKAWAY
    return EventKind.REVERSAL if s != prev_dir else EventKind.STOP_AND_GO


class RestAt(IntEnum):
    """Where a predicted velocity zero falls in a step (:func:`rest_in_step`)."""

    NONE = 0  #: not in the step: the slide lasts the whole step
    INSIDE = 1  #: inside the step: an event there
    END = 2  #: at the step's end (within a relative 1e-12): decided at the next step


def rest_in_step(t_rest: float, dt: float) -> RestAt:
    """Classify a velocity zero ``t_rest`` s ahead against a step of ``dt`` s (the snap rule of both the
    reference simulator and the reconstruction of co-simulated loops)."""
    if not t_rest <= dt * (1.0 + _SNAP):
        return RestAt.NONE
    return RestAt.END if t_rest >= dt * (1.0 - _SNAP) else RestAt.INSIDE


def _decay_integrals(h: float) -> tuple[float, float]:
    """Scalar ``(1 - e^{-h}, h - 1 + e^{-h})`` without cancellation (series for ``|h| < 0.5``)."""
    e1 = -math.expm1(-h)
    if abs(h) >= 0.5:
        return e1, h - e1
    term = h * h / 2.0  # sum_{k>=2} (-h)^k / k!
    e2 = term
    k = 2
    while abs(term) > 1e-17 * abs(e2):
        k += 1
        term *= -h / k
        e2 += term
    return e1, e2


def slide_propagate(x0: float, v0: float, force: float, m: float, b: float, dt: float) -> tuple[float, float]:
    """Closed-form motion of ``m x'' + b x' = force`` (constant) over ``dt`` seconds.

    ``x = x0 + v0 (1 - e^{-h})/beta + (F/m)(h - 1 + e^{-h})/beta^2``,
    ``v = v0 e^{-h} + (F/m)(1 - e^{-h})/beta`` with ``beta = b/m``, ``h = beta dt``.

    Parameters
    ----------
    x0, v0 : float
        Initial position (rad) and velocity (rad/s).
    force : float
        Constant net force ``u - fc s`` during the slide, N m.
    m, b : float
        Mass (kg m^2) and viscous damping (N m s), ``b > 0``.
    dt : float
        Duration, s.

    Returns
    -------
    x, v : float
        State after ``dt``.
    """
    beta = b / m
    e1, e2 = _decay_integrals(beta * dt)
    acc = force / m
    return x0 + v0 * e1 / beta + acc * e2 / beta**2, v0 * (1.0 - e1) + acc * e1 / beta


def time_to_rest(v0: float, force: float, m: float, b: float) -> float:
    """Time (s) until ``v = 0`` under ``m v' + b v = force``; ``inf`` if the velocity never vanishes.

    ``v(t) = F/b + (v0 - F/b) e^{-beta t}`` vanishes iff ``F`` opposes ``v0``, at
    ``t* = log1p(-v0 b / F) / beta``.
    """
    if v0 == 0.0:
        return 0.0
    if force == 0.0 or math.copysign(1.0, force) == math.copysign(1.0, v0):
        return math.inf
    return math.log1p(-v0 * b / force) * (m / b)


def simulate_sampled_p_control(
    m: float,
    b: float,
    fc: float,
    kp: float,
    tau: float,
    x0: float,
    v0: float,
    n_samples: int,
    x_limit: float = math.inf,
) -> SampledRun:
    """Exact simulation of Eq. 1 with the ZOH P law ``u = -kp x(t_j)``.

    Parameters
    ----------
    m : float
        Mass (inertia), kg m^2.
    b : float
        Viscous damping, N m s, ``> 0``.
    fc : float
        Coulomb friction, N m, ``>= 0`` (0: purely viscous plant).
    kp : float
        Proportional gain, N m/rad, ``> 0``.
    tau : float
        Sampling time, s.
    x0, v0 : float
        Initial state (rad, rad/s).
    n_samples : int
        Number of sampling periods to simulate.
    x_limit : float, optional
        Stop early (truncating the arrays) once ``|x_j|`` exceeds this value (divergence).

    Returns
    -------
    SampledRun
        States at every sampling instant and all located events.
    """
    if not (m > 0 and b > 0 and kp > 0 and tau > 0 and fc >= 0):
        raise ValueError(f"need m, b, kp, tau > 0 and fc >= 0, got m={m}, b={b}, kp={kp}, tau={tau}, fc={fc}")
    n = int(n_samples)
    xs = np.empty(n + 1)
    vs = np.empty(n + 1)
    modes = np.zeros(n + 1, dtype=int)
    n_ev = np.zeros(n, dtype=int)
    events = EventLog()
    x, v = float(x0), float(v0)
    prev_dir = int(np.sign(v))  # direction of the last slide (0 if never slid)
    stuck_forever: int | None = None
    last = n

    for j in range(n + 1):
        tj = j * tau
        u = -kp * x
        xs[j], vs[j] = x, v
        # --- decision at the sampling instant -------------------------------------------------------
        events_here = 0
        if v == 0.0:
            if abs(u) <= fc:
                modes[j] = Mode.STUCK
                if prev_dir != 0:  # arrived at rest exactly at t_j
                    events.add(tj, x, EventKind.STICK)
                    events_here += 1
                stuck_forever = j
                prev_dir = 0
                last = j
                if j < n:
                    n_ev[j] = events_here
                break
            s = 1 if u > 0 else -1
            events.add(tj, x, departure_kind(prev_dir, s))
            events_here += 1
        else:
            s = 1 if v > 0 else -1
        modes[j] = s
        if j == n:
            break
        if abs(x) > x_limit:
            last = j
            break
        # --- propagate over [t_j, t_j + tau) ---------------------------------------------------------
        remaining = tau
        t = tj
        while True:
            force = u - fc * s
            t_rest = time_to_rest(v, force, m, b) if v != 0.0 else math.inf
            at = rest_in_step(t_rest, remaining)
            if at is RestAt.END:  # at the sample end: decided at t_{j+1}
                x, _ = slide_propagate(x, v, force, m, b, remaining)
                v = 0.0
                prev_dir = s
                break
            if at is RestAt.INSIDE:
                x, _ = slide_propagate(x, v, force, m, b, t_rest)
                v = 0.0
                t += t_rest
                remaining -= t_rest
                events_here += 1
                if abs(u) <= fc:  # sticks for the rest of the sample; x is held
                    events.add(t, x, EventKind.STICK)
                    prev_dir = 0
                    break
                events.add(t, x, EventKind.REVERSAL)  # |u| > fc: F = u - fc sgn(u) drives it the other way
                s = 1 if u > 0 else -1
                continue
            x, v = slide_propagate(x, v, force, m, b, remaining)
            prev_dir = s
            break
        n_ev[j] = events_here

    if stuck_forever is not None:
        xs[last:] = xs[last]
        vs[last:] = 0.0
        modes[last:] = Mode.STUCK
        last = n
    return SampledRun.at_samples(xs[: last + 1].copy(), vs[: last + 1].copy(), modes[: last + 1].copy(),
                                 n_ev[:last].copy(), events, stuck_forever, m=m, b=b, fc=fc, kp=kp, tau=tau)


def simulate_effective_viscous(eff: EffectiveViscousParameters, kp: float, tau: float, n_samples: int,
                               x_limit: float = math.inf) -> SampledRun:
    """The same sampled loop with the describing-function model of Sec. 3.2: damping ``eff.b = b_v + b_C``, no
    Coulomb term, from ``(eff.x0, eff.v0)`` (Table 1, right: :data:`TABLE1_EFFECTIVE`); ``kp`` (N m/rad), ``tau``
    (s), ``n_samples`` and ``x_limit`` as for :func:`simulate_sampled_p_control`."""
    return simulate_sampled_p_control(eff.m, eff.b, 0.0, kp, tau, eff.x0, eff.v0, n_samples, x_limit)
