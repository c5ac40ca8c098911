"""The co-simulation master over fmpy slaves: it interprets a :class:`~frictionfmu.plan.Plan`.

The plan (:mod:`frictionfmu.plan`) holds every decision of a run -- call order, start values, links,
coupling, time grid, recorded points, signal values -- and its module docstring gives the call sequence.
This module only makes those calls, one variable per get/set, through :class:`~frictionfmu.fmu.Slave`.
The master is generic: it knows nothing of friction or of the papers; any FMI 2.0 or 3.0 CS FMU works.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .fmu import FmuError, Slave, settle
from .plan import AlgebraicLoopError, Plan, build_plan, dependency_order, event_tol
from .scenario import Scenario

__all__ = ["AlgebraicLoopError", "Master", "dependency_order", "run_scenario"]


class Master:
    """Run one scenario; reusable (a run after the first resets the FMUs first).

    Parameters
    ----------
    scenario : the validated scenario
    fmi_version : override the scenario's FMI version (2 or 3)
    parameters : extra start values, ``{"instance.name": value}``, applied after the scenario's
    slaves : already created slaves to reuse (sweeps reset and reuse instances), keyed by instance
    coupling : ``"gauss-seidel"`` (default) or ``"jacobi"`` (see :mod:`frictionfmu.plan`)
    plan : an already built plan of ``scenario`` (then ``fmi_version``, ``parameters``, ``coupling`` are its)
    """

    def __init__(self, scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None, slaves: dict[str, Slave] | None = None, *,
                 coupling: str = "gauss-seidel", plan: Plan | None = None) -> None:
        self.sc = scenario
        self.plan = plan or build_plan(scenario, fmi_version, parameters, coupling=coupling)
        self.fmi_version = self.plan.fmi_version
        self.slaves: dict[str, Slave] = {}
        for inst, path in zip(self.plan.instances, self.plan.fmus, strict=True):
            self.slaves[inst] = slaves[inst] if slaves and inst in slaves else Slave(path, instance_name=inst)
        for k in self.plan.event_slaves:
            s = self.slaves[self.plan.instances[k]]
            if not s.event_mode:
                raise FmuError(f"{s.name}: the plan drives it in FMI 3 event mode, but it was instantiated "
                               "without eventModeUsed")
        self._list = [self.slaves[i] for i in self.plan.instances]
        self.order = [self.plan.instances[k] for k in self.plan.order]

    @property
    def extra(self) -> dict[str, float]:
        return self.plan.overrides

    def record_names(self) -> list[str]:
        return self.plan.names

    def run(self, stop: float | None = None, *, step: float | None = None,
            every: int | None = None) -> np.ndarray:
        """Initialise, step to ``stop`` and return the recorded results.

        Parameters
        ----------
        stop : end time [s] (default: the plan's)
        step : communication step [s] (default: the plan's)
        every : record every ``every``-th communication point (and always the last one); default the plan's

        Returns
        -------
        numpy structured array with a ``time`` field [s] and one float64 field per recorded variable
        (``"instance.variable"``), one row per recorded communication point.
        """
        return self._run(self.plan.with_run(stop=stop, step=step, every=every))

    def reset(self, parameters: dict[str, float] | None = None) -> None:
        """FMI-reset every FMU (back to the instantiated state); optionally replace the parameter overrides.

        Parameters
        ----------
        parameters : the new ``{"instance.name": value}`` overrides (applied after the scenario's), or
            None to keep the current ones
        """
        if parameters is not None:
            self.plan = self.plan.with_run(parameters=parameters)
        for k in self.plan.order:
            self._list[k].reset()

    def rerun(self, parameters: dict[str, float], stop: float | None = None, *, step: float | None = None,
              every: int | None = None) -> np.ndarray:
        """Run again with new parameter overrides (the sweep form of :meth:`run`).

        Parameters
        ----------
        parameters : ``{"instance.name": value}`` overrides, applied after the scenario's start values;
            variables not named here get the scenario's (or the FMU's) start values again
        stop, step, every : as for :meth:`run`
        """
        self.plan = self.plan.with_run(parameters=parameters)
        return self.run(stop, step=step, every=every)

    def _must_reset(self) -> bool:
        """A run starts with an FMI reset of every FMU (in order) if any of them has been set up already."""
        return any(s.used for s in self._list)

    def _run(self, p: Plan) -> np.ndarray:
        sl = self._list
        t0, t_end = p.start, p.stop
        if self._must_reset():
            for k in p.order:
                sl[k].reset()
        for k, starts in zip(p.order, p.starts, strict=True):
            s = sl[k]
            s.setup(t0, t_end, {st.var.name: st.value for st in starts})
        for k, links in zip(p.order, p.init_links, strict=True):
            for ln in links:
                if ln.signal >= 0:
                    val = float(p.signal_values[ln.signal, 0])
                else:
                    assert ln.src is not None
                    val = sl[ln.src.slave].get(ln.src.name)  # FMI: outputs are available in Initialization Mode
                sl[ln.dst.slave].set(ln.dst.name, val)
            sl[k].exit_init()
        out = np.zeros(len(p.record_at), dtype=p.dtype)
        rec = [(sl[v.slave], v.name) for v in p.record]
        names = p.names
        jacobi = p.coupling == "jacobi"
        step_order = [sl[k] for k in p.order]
        ev = [sl[k] for k in p.event_slaves] if p.cut else []
        te = min((s.next_event for s in ev), default=math.inf)
        next_row, row_i = int(p.record_at[0]), 0
        n_steps = p.n_steps
        n, t, on_grid, at_event = 0, float(p.times[0]), True, False
        extra: list[tuple[int, tuple[float, ...]]] = []  # (grid rows before it, row) of recorded event points
        while True:  # the loop of plan.py's docstring
            if at_event:
                for s in ev:
                    s.enter_event_mode()
            self._links(p, n, t, jacobi)
            if at_event:
                te = settle(ev, t, functools.partial(self._links, p, n, t, jacobi), relink_after=not jacobi)
            if on_grid and n == next_row:
                row = out[row_i]
                row["time"] = t
                for name, (s, var) in zip(names, rec, strict=True):
                    row[name] = s.get(var)
                row_i += 1
                next_row = int(p.record_at[row_i]) if row_i < len(p.record_at) else -1
            elif p.record_events and at_event and not on_grid:
                extra.append((row_i, (t, *(s.get(var) for s, var in rec))))
            if on_grid and n == n_steps:
                break
            grid = float(p.times[n + 1])
            if te < grid - event_tol(grid):
                t_next, on_next, at_event = te, False, True
            else:
                t_next, on_next, at_event = grid, True, abs(te - grid) <= event_tol(grid)
            h = float(p.steps[n]) if on_grid and on_next else t_next - t
            for s in step_order:
                s.do_step(t, h)
            n += 1 if on_next else 0
            t, on_grid = t_next, on_next
        if extra:
            out = np.insert(out, [k for k, _ in extra], np.array([r for _, r in extra], dtype=p.dtype))
        return out

    def _links(self, p: Plan, n: int, t: float, jacobi: bool) -> None:
        """Every loop link at t in [times[n], times[n+1]): Gauss-Seidel get-set by link, Jacobi gets first."""
        sl = self._list
        sig, slope, dt = p.signal_values, p.signal_slopes, t - float(p.times[n])
        if jacobi:
            vals = [float(sig[ln.signal, n] + slope[ln.signal, n] * dt) if ln.signal >= 0
                    else sl[ln.src.slave].get(ln.src.name) for ln in p.links]  # type: ignore[union-attr]
            for ln, val in zip(p.links, vals, strict=True):
                sl[ln.dst.slave].set(ln.dst.name, val)
        else:
            for ln in p.links:
                val = (float(sig[ln.signal, n] + slope[ln.signal, n] * dt) if ln.signal >= 0
                       else sl[ln.src.slave].get(ln.src.name))  # type: ignore[union-attr]
                sl[ln.dst.slave].set(ln.dst.name, val)

    def close(self) -> None:
        for s in self.slaves.values():
            try:
                s.terminate()
            except FmuError:
                pass
            s.free()


def run_scenario(scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None) -> np.ndarray:
    """Instantiate, run and free: the one-call form of :class:`Master`."""
    m = Master(scenario, fmi_version=fmi_version, parameters=parameters)
    try:
        return m.run()
    finally:
        m.close()
