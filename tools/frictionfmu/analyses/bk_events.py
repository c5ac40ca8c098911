"""The exact event sequence of a co-simulated Budai & Kovács (2017) loop, from its communication points.

The co-simulation records the plant's state ``(x_n, v_n)`` and the held control ``u_n`` at every
communication point ``t_n = n h`` (``h = tau / k``, ``k`` an integer, so every sampling instant
``t_j = j tau`` is a communication point). Over ``[t_n, t_n + h)`` the plant of Eq. 1 is linear with the
constant force ``u_n - fc s``, ``s = sgn(v)``: under a constant force the velocity has at most one zero in
a step, so the extrema of ``x(t)`` (the velocity zeros that :func:`~frictionfmu.analytic.budai_kovacs.envelope`
needs) follow exactly from the recorded state at the start of the step by the closed form of
:func:`~frictionfmu.analytic.budai_kovacs.slide_propagate` and
:func:`~frictionfmu.analytic.budai_kovacs.time_to_rest`; the co-simulation decides everything
else. The result is a :class:`~frictionfmu.analytic.budai_kovacs.SampledRun` built from the
co-simulated states at the sampling instants, so the reference simulator's classification
(:func:`~frictionfmu.analytic.budai_kovacs.classify_run`) applies unchanged.

Two consistency measures come with it, so a wrong FMU cannot hide behind the reconstruction:

* ``residual``: the closed-form continuation of every step, compared with the co-simulated state at the
  next communication point (relative to the largest ``|x|`` and ``|v|`` of the run);
* ``event_time_error``: where the plant reports its own events (``events``, ``t_event`` outputs;
  FrictionMass has none when ``fc = fs = 0``), the difference between its last event time in a step and
  ours, and ``event_step_mismatch``, the number of steps where one side has an event and the other none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analytic import budai_kovacs as bk

__all__ = ["LoopRun", "reconstruct"]


@dataclass(frozen=True)
class LoopRun:
    """A co-simulated loop as the reference simulator's :class:`~frictionfmu.analytic.budai_kovacs.SampledRun`.

    Attributes
    ----------
    run : SampledRun
        States at the sampling instants (co-simulated) and the events located from them.
    residual : float
        Largest relative mismatch between the closed-form continuation of a step and the co-simulated
        state at its end (dimensionless; round-off ~1e-15 for an exact plant).
    event_time_error : float
        Largest ``|t_event(plant) - t_event(reconstructed)|`` over the steps where both have one, s
        (NaN when the plant reports no events).
    event_step_mismatch : int
        Steps where the plant counted an event and the reconstruction found none, or the reverse.
    steps_per_sample : int
        ``k = tau / h``.
    """

    run: bk.SampledRun
    residual: float
    event_time_error: float
    event_step_mismatch: int
    steps_per_sample: int


def reconstruct(
    res: np.ndarray,
    m: float,
    b: float,
    fc: float,
    kp: float,
    tau: float,
    plant: str = "plant",
    ctrl: str = "ctrl",
) -> LoopRun:
    """Events and sampling-instant states of a co-simulated loop ``ctrl -> plant``.

    Parameters
    ----------
    res : numpy structured array
        Result of :meth:`frictionfmu.master.Master.run` with ``time`` and the fields ``<plant>.x`` (rad),
        ``<plant>.v`` (rad/s), ``<ctrl>.u`` (N m); ``<plant>.events`` and ``<plant>.t_event`` (s) are used
        when present. The communication step must divide ``tau``.
    m, b, fc : float
        Plant mass (kg m^2), viscous damping (N m s) and Coulomb friction (N m) of Eq. 1, as given to the
        FMU (``fs = fc``).
    kp : float
        Proportional gain, N m/rad.
    tau : float
        Sampling time, s.
    plant, ctrl : str
        Instance names in ``res``.

    Returns
    -------
    LoopRun

    Raises
    ------
    ValueError
        If the communication step does not divide ``tau`` (to 1e-9) or a field is missing.
    """
    t = np.asarray(res["time"], dtype=float)
    x = np.asarray(res[f"{plant}.x"], dtype=float)
    v = np.asarray(res[f"{plant}.v"], dtype=float)
    u = np.asarray(res[f"{ctrl}.u"], dtype=float)
    names = res.dtype.names or ()
    fmu_events = np.asarray(res[f"{plant}.events"], dtype=float) if f"{plant}.events" in names else None
    fmu_t_event = np.asarray(res[f"{plant}.t_event"], dtype=float) if f"{plant}.t_event" in names else None
    if t.size < 2:
        raise ValueError("the result has fewer than two communication points")
    h = float(t[1] - t[0])
    k = round(tau / h)
    if k < 1 or abs(k * h - tau) > 1e-9 * tau:
        raise ValueError(f"communication step h = {h:g} s does not divide tau = {tau:g} s")
    n_rows = t.size
    n_samples = (n_rows - 1) // k
    x_scale = max(float(np.max(np.abs(x))), 1e-300)
    v_scale = max(float(np.max(np.abs(v))), 1e-300)

    events = bk.EventLog()
    ev_step: list[int] = []  # communication step index n of each event (events at t_n belong to step n)
    modes = np.zeros(n_samples + 1, dtype=int)
    n_ev = np.zeros(n_samples, dtype=int)
    prev_dir = int(np.sign(v[0]))
    at_rest_next = v[0] == 0.0  # the velocity is zero at the current communication point
    stuck_forever: int | None = None
    residual = 0.0

    def add(time: float, pos: float, kind: bk.EventKind, n: int) -> None:
        events.add(time, pos, kind)
        ev_step.append(n)
        if n // k < n_samples:
            n_ev[n // k] += 1

    for n in range(n_rows):
        sampling = n % k == 0
        j = n // k
        at_rest = at_rest_next
        # --- the decision at t_n (a velocity zero exactly at a communication point) --------------------------
        if at_rest and abs(u[n]) <= fc:
            if prev_dir != 0:  # arrived at rest exactly at t_n
                add(t[n], x[n], bk.EventKind.STICK, n)
                prev_dir = 0
            if sampling:
                stuck_forever = j
                modes[j] = bk.Mode.STUCK
                break
            s = 0
        elif at_rest:
            s = 1 if u[n] > 0 else -1
            add(t[n], x[n], bk.departure_kind(prev_dir, s), n)
        else:
            s = 1 if v[n] > 0 else -1
        if sampling and j <= n_samples:
            modes[j] = s
        if n == n_rows - 1:
            break
        # --- the closed-form step [t_n, t_n + h) ------------------------------------------------------------
        x0, v0 = x[n], (0.0 if at_rest else v[n])
        at_rest_next = False
        if s == 0:
            xp, vp = x0, 0.0
            at_rest_next = True
        else:
            force = u[n] - fc * s
            t_rest = bk.time_to_rest(v0, force, m, b) if v0 != 0.0 else math.inf
            at = bk.rest_in_step(t_rest, h)
            if at is not bk.RestAt.NONE:
                if at is bk.RestAt.END:  # at the end of the step: decided at t_{n+1}
                    xp, _ = bk.slide_propagate(x0, v0, force, m, b, h)
                    vp = 0.0
                    prev_dir = s
                    at_rest_next = True
                else:
                    xr, _ = bk.slide_propagate(x0, v0, force, m, b, t_rest)
                    if abs(u[n]) <= fc:
                        add(t[n] + t_rest, xr, bk.EventKind.STICK, n)
                        prev_dir = 0
                        xp, vp = xr, 0.0
                        at_rest_next = True
                    else:
                        add(t[n] + t_rest, xr, bk.EventKind.REVERSAL, n)
                        s2 = 1 if u[n] > 0 else -1
                        xp, vp = bk.slide_propagate(xr, 0.0, u[n] - fc * s2, m, b, h - t_rest)
                        prev_dir = s2
            else:
                xp, vp = bk.slide_propagate(x0, v0, force, m, b, h)
                prev_dir = s
        if at_rest_next and v[n + 1] != 0.0:
            at_rest_next = False  # the plant decided otherwise; the residual shows by how much
        residual = max(residual, abs(xp - x[n + 1]) / x_scale, abs(vp - v[n + 1]) / v_scale)

    last = n_samples if stuck_forever is None else stuck_forever
    idx = np.arange(last + 1) * k
    xs = x[idx].copy()
    vs = v[idx].copy()
    if stuck_forever is not None:
        pad = n_samples - last
        xs = np.concatenate([xs, np.full(pad, xs[-1])])
        vs = np.concatenate([vs, np.zeros(pad)])
        modes[last:] = bk.Mode.STUCK
    run = bk.SampledRun.at_samples(xs, vs, modes, n_ev, events, stuck_forever, m=m, b=b, fc=fc, kp=kp, tau=tau)
    t_err, mismatch = _compare_with_plant_events(fmu_events, fmu_t_event, events.t, ev_step, n_rows, last * k)
    return LoopRun(run, residual, t_err, mismatch, k)


def _compare_with_plant_events(
    events: np.ndarray | None,
    t_event: np.ndarray | None,
    ev_t: list[float],
    ev_step: list[int],
    n_rows: int,
    n_last: int,
) -> tuple[float, int]:
    """Event-time error and mismatch count against the plant's own ``events``/``t_event`` outputs."""
    if events is None or t_event is None or not np.any(np.diff(events[: n_last + 1]) != 0):
        return math.nan, 0
    ours: dict[int, float] = {}
    for tt, n in zip(ev_t, ev_step, strict=True):
        ours[n] = tt  # the last event of step n
    theirs = {n: float(t_event[n + 1]) for n in range(min(n_last, n_rows - 1)) if events[n + 1] != events[n]}
    err = 0.0
    mismatch = 0
    for n in set(ours) | set(theirs):
        if n >= n_last:
            continue
        if n in ours and n in theirs:
            err = max(err, abs(ours[n] - theirs[n]))
        else:
            mismatch += 1
    return err, mismatch
