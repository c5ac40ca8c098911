"""The co-simulation master: fixed communication step, dependency-ordered, over fmpy slaves.

At every communication point t_n = start + n h (computed from n, so no drift):

1. the FMUs are visited in dependency order (an FMU whose outputs depend directly on an input comes after
   the FMU that drives that input); each gets its connected inputs and signals set from the current
   outputs, so direct feedthrough is respected within the same communication point;
2. the recorded variables are stored (row n of a numpy structured array);
3. every FMU does ``doStep(t_n, h)``.

The master is generic: it knows nothing of friction or of the papers; any FMI 2.0 or 3.0 CS FMU works.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .fmu import FmuError, Slave, fmu_path
from .scenario import Scenario, ScenarioError


class AlgebraicLoopError(RuntimeError):
    """The connections form a loop of direct feedthrough, which a fixed-step master cannot order."""


@dataclass
class _Link:
    src: Slave | None
    src_var: str
    dst: Slave
    dst_var: str
    signal: Callable[[float], float] | None = None


def dependency_order(names: list[str], edges: set[tuple[str, str]]) -> list[str]:
    """Topological order of FMU instances for edges (a, b): a's output feeds b's feedthrough input."""
    order: list[str] = []
    indeg = {n: 0 for n in names}
    for _, b in edges:
        indeg[b] += 1
    ready = [n for n in names if indeg[n] == 0]
    while ready:
        n = ready.pop(0)
        order.append(n)
        for a, b in sorted(edges):
            if a == n:
                indeg[b] -= 1
                if indeg[b] == 0:
                    ready.append(b)
    if len(order) != len(names):
        loop = sorted(n for n in names if n not in order)
        raise AlgebraicLoopError(f"direct-feedthrough loop among {', '.join(loop)}")
    return order


class Master:
    """Run one scenario.

    Parameters
    ----------
    scenario : the validated scenario
    fmi_version : override the scenario's FMI version (2 or 3)
    parameters : extra start values, ``{"instance.name": value}``, applied after the scenario's
    slaves : already created slaves to reuse (sweeps reset and reuse instances), keyed by instance
    """

    def __init__(self, scenario: Scenario, fmi_version: int | None = None,
                 parameters: dict[str, float] | None = None, slaves: dict[str, Slave] | None = None) -> None:
        self.sc = scenario
        self.fmi_version = fmi_version or scenario.fmi_version
        self.extra = dict(parameters or {})
        self.slaves: dict[str, Slave] = {}
        for inst, spec in scenario.fmus.items():
            if slaves and inst in slaves:
                self.slaves[inst] = slaves[inst]
                continue
            path = fmu_path(spec.fmu, self.fmi_version)
            if not path.exists():
                raise ScenarioError(scenario.file, f"fmus.{inst}.fmu",
                                    f"{path} does not exist (build ours with 'make fmus')")
            self.slaves[inst] = Slave(path, instance_name=inst)
        self._check_names()
        self.order = self._order()

    def _split(self, ref: str, key: str) -> tuple[Slave, str]:
        inst, var = ref.split(".")
        s = self.slaves[inst]
        if var not in s.vars:
            raise ScenarioError(self.sc.file, key, f"{s.md.modelName} ({inst}) has no variable {var!r}")
        return s, var

    def _check_names(self) -> None:
        for i, c in enumerate(self.sc.connections):
            s, v = self._split(c.src, f"connections[{i}].from")
            if s.vars[v].causality != "output":
                raise ScenarioError(self.sc.file, f"connections[{i}].from", f"{c.src} is not an output")
            d, w = self._split(c.dst, f"connections[{i}].to")
            if d.vars[w].causality != "input":
                raise ScenarioError(self.sc.file, f"connections[{i}].to", f"{c.dst} is not an input")
        for i, sg in enumerate(self.sc.signals):
            d, w = self._split(sg.dst, f"signals[{i}].to")
            if d.vars[w].causality != "input":
                raise ScenarioError(self.sc.file, f"signals[{i}].to", f"{sg.dst} is not an input")
        for i, r in enumerate(self.sc.record):
            self._split(r, f"record.variables[{i}]")
        for inst, spec in self.sc.fmus.items():
            for k in spec.parameters:
                self._split(f"{inst}.{k}", f"fmus.{inst}.parameters.{k}")
        for ref in self.extra:
            self._split(ref, f"(override {ref})")

    def _order(self) -> list[str]:
        edges: set[tuple[str, str]] = set()
        for c in self.sc.connections:
            si, _ = c.src.split(".")
            di, dv = c.dst.split(".")
            feed = self.slaves[di].outputs_with_feedthrough()
            if any(dv in deps for deps in feed.values()):
                edges.add((si, di))
        return dependency_order(list(self.slaves), edges)

    def record_names(self) -> list[str]:
        if self.sc.record:
            return list(self.sc.record)
        return [f"{i}.{v.name}" for i, s in self.slaves.items() for v in s.vars.values()
                if v.causality == "output" and v.type == "Real"]

    def run(self, stop: float | None = None) -> np.ndarray:
        """Initialise, step to ``stop`` (default: the scenario's) and return the recorded results.

        Returns
        -------
        numpy structured array with a ``time`` field [s] and one float64 field per recorded variable
        (``"instance.variable"``), one row per communication point.
        """
        sc = self.sc
        t0, h = sc.start, sc.step
        t_end = sc.stop if stop is None else stop
        n_steps = round((t_end - t0) / h)
        if abs(t0 + n_steps * h - t_end) > 1e-9 * max(1.0, abs(t_end)):
            raise ScenarioError(sc.file, "scenario.step", f"step {h} does not divide stop - start = {t_end - t0}")
        params: dict[str, dict[str, float]] = {i: dict(s.parameters) for i, s in sc.fmus.items()}
        for ref, val in self.extra.items():
            inst, var = ref.split(".")
            params[inst][var] = val
        for inst in self.order:
            self.slaves[inst].setup(t0, t_end, params[inst])
        links: dict[str, list[_Link]] = {i: [] for i in self.slaves}
        for c in sc.connections:
            s, v = c.src.split(".")
            d, w = c.dst.split(".")
            links[d].append(_Link(self.slaves[s], v, self.slaves[d], w))
        for sg in sc.signals:
            d, w = sg.dst.split(".")
            links[d].append(_Link(None, "", self.slaves[d], w, signal=sg.value))
        # initialization: propagate start outputs through the graph in order, then exit init
        for inst in self.order:
            self._propagate(links[inst], t0, in_init=True)
            self.slaves[inst].exit_init()
        names = self.record_names()
        refs = [(self.slaves[r.split(".")[0]], self.slaves[r.split(".")[0]].vars[r.split(".")[1]]) for r in names]
        out = np.zeros(n_steps + 1, dtype=[("time", "f8"), *[(n, "f8") for n in names]])
        ahead, behind = self._split_links(links)
        for n in range(n_steps + 1):
            t = t0 + n * h
            for inst in self.order:
                self._propagate(ahead[inst], t, in_init=False)
            self._propagate(behind, t, in_init=False)
            row = out[n]
            row["time"] = t
            for name, (s, v) in zip(names, refs, strict=True):
                row[name] = s.get(v.name)
            if n == n_steps:
                break
            for inst in self.order:
                self.slaves[inst].do_step(t, h)
        return out

    def _split_links(self, links: dict[str, list[_Link]]) -> tuple[dict[str, list[_Link]], list[_Link]]:
        """Links set in dependency order, and the links set after them (feedback into inputs without direct
        feedthrough: their source comes at or after their destination in the order, so it must be read only
        once its own inputs are set, e.g. a sampled controller's fresh output into a plant at t_j)."""
        pos = {inst: i for i, inst in enumerate(self.order)}
        inst_of = {id(s): i for i, s in self.slaves.items()}

        def late(dst: str, ln: _Link) -> bool:
            return ln.src is not None and pos[inst_of[id(ln.src)]] >= pos[dst]

        ahead = {i: [ln for ln in links[i] if not late(i, ln)] for i in self.order}
        behind = [ln for i in self.order for ln in links[i] if late(i, ln)]
        return ahead, behind

    @staticmethod
    def _propagate(links: list[_Link], t: float, in_init: bool) -> None:
        for ln in links:
            if ln.signal is not None:
                val = ln.signal(t)
            else:
                assert ln.src is not None
                try:
                    val = ln.src.get(ln.src_var)
                except FmuError:
                    if in_init:
                        continue  # an output not yet available during initialization keeps the input's start
                    raise
            ln.dst.set(ln.dst_var, val)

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
