"""The plan of one co-simulation run: every decision about a run, made once, for both engines.

:func:`build_plan` turns a scenario, an FMI version and parameter overrides into a frozen :class:`Plan`:
which FMU files, the call (dependency) order, the start values per FMU in call order, the initialisation
links, the loop's links (ordered ones, then feedback ones), the recorded variables, the time grid with the
recorded points, the signal values on that grid and the coupling. It reads only modelDescriptions
(:func:`frictionfmu.fmu.model_info`), never instantiates anything. Every rule about a run lives here:

- link ordering (:func:`dependency_order`, :func:`_loop_links`), the step-divides check and the time grid
  (:func:`time_grid`), the recorded points (``every``; row count = ``len(record_at)``), the default record
  (every Real output), the name and causality checks (a :class:`ScenarioError` naming the key);
- signal lookup: :attr:`Plan.signal_values` is ``Signal.values_at(Plan.times)``, one row per signal;
  the engines only index that table;
- the value set checks are :func:`frictionfmu.fmu.refusal` (the C loop applies the same rule).

The engines interpret a plan: :class:`frictionfmu.master.Master` with fmpy calls,
:class:`frictionfmu.native.NativeMaster` by marshalling it to C (``native_loop.c``). Both do exactly:

    init:  per FMU in ``order``: its ``starts``, then setup/enter initialisation at ``start``;
           per FMU in ``order``: its ``init_links`` (a source not readable yet is skipped), exit init;
    loop:  for n = 0 .. n_steps (t = ``times[n]``):
             links: gauss-seidel: for each link in ``links``: get source (or ``signal_values[k, n]``), set;
                    jacobi: every source first (in ``links`` order), then every set;
             record at n if n is in ``record_at`` (one get per variable);
             unless n == n_steps: every FMU in ``order`` does doStep(t, ``steps[n]``).

Coupling: ``"gauss-seidel"`` (the default) sets each FMU's inputs in dependency order, so direct feedthrough
is respected within a communication point; ``"jacobi"`` reads every link's source before setting any input
(every FMU steps on outputs no input of this point has changed: all links act as feedback links), the fixed-
step Jacobi scheme of libcosim, as an exact reference for it. Initialisation is the same in both.

Signals and step cutting (issues 17, 19). ``times`` is the user's grid ``start + n step`` together with
every signal breakpoint between (:func:`time_grid`); ``record_at`` holds the grid points only, so the
recorded grid stays the user's. Signal row ``j`` at a time ``t`` of ``[times[n], times[n+1])`` is
``signal_values[j, n] + signal_slopes[j, n] * (t - times[n])`` (slope 0 for held values); a linear signal
with a rate input (``rate_to``, or the destination FMU's input ``d<variable>``) has a second row, its slope,
linked to that input, so the FMU sees ``u + du (t - t_k)`` exactly over each step.

FMI 3.0 event mode. ``event_slaves`` are the FMUs driven with eventModeUsed (:func:`frictionfmu.fmu.
uses_event_mode`); they leave initialisation through Event Mode (updateDiscreteStates until settled, their
first next event time, enterStepMode). When ``cut`` (every FMU can handle a variable communication step;
the signal breakpoints are then in ``times`` too), the loop also stops at the earliest announced time
event ``te``:

    t, n = times[0], 0; te = the least next event time of the event slaves (inf if none or not cut)
    repeat:
      if t is an event point: every event slave (in order) enterEventMode;
      links at t;
      if t is an event point: iterate (at most MAX_EVENT_ITERATIONS): every event slave updateDiscreteStates,
        its next event time kept; stop when none needs another update, else links again; then (Gauss-Seidel
        only) links again, so that outputs the update changed reach their inputs; every event slave
        enterStepMode; te = the least kept next event time;
      record if t is times[n] and n is in record_at, or (``record_events``) if t is an event point between
        grid points; stop after the last point;
      grid = times[n + 1]: if te < grid - tol(grid): step to te (an event point inside the interval);
      else step to grid (n += 1), an event point if |te - grid| <= tol(grid); tol(t) = EVENT_TOL max(1, |t|);
      every FMU in order: doStep(t, t_next - t).

Without event mode (FMI 2.0, or FMUs that lack it) the loop is the fixed one above, with the controllers'
own warnings when their instants fall between communication points.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fmu import FmuNotBuiltError, ModelInfo, VarRef, fmu_path, model_info, uses_event_mode
from .scenario import Scenario, ScenarioError, Signal

COUPLINGS = ("gauss-seidel", "jacobi")
MAX_STEPS = 10**8  # communication steps of one run (at 1e8 its time grid alone is 0.8 GB)
EVENT_TOL = 1e-14  # a time event within EVENT_TOL max(1, |t|) [s] of a grid point happens at that point


def lands_on_time_events(sc: Scenario, fmi_version: int | None = None) -> bool:
    """Whether a run of ``sc`` stops at its FMUs' announced time events (FMI 3.0 event mode and variable
    steps, see the module docstring), so that no controller instant waits for the communication grid."""
    p = build_plan(sc, fmi_version)
    return p.cut and bool(p.event_slaves)


def event_tol(t: float) -> float:
    """The distance [s] within which a time event and a grid point are one instant (see the docstring)."""
    return EVENT_TOL * max(1.0, abs(t))


class AlgebraicLoopError(RuntimeError):
    """The connections form a loop of direct feedthrough, which a fixed-step master cannot order."""


@dataclass(frozen=True)
class Var:
    """One variable of one FMU instance of the plan (``slave``: its index in :attr:`Plan.instances`)."""

    inst: str
    slave: int
    name: str
    vr: int
    type: str  # "Real", "Integer", "Boolean"

    @property
    def ref(self) -> str:
        return f"{self.inst}.{self.name}"


@dataclass(frozen=True)
class Link:
    """``dst <- src`` (an output), or ``dst <- signal_values[signal]`` when ``signal >= 0``."""

    dst: Var
    src: Var | None = None
    signal: int = -1


@dataclass(frozen=True)
class Start:
    var: Var
    value: float


@dataclass(frozen=True, eq=False)
class Plan:
    """One run, decided (see the module docstring for how the engines read it)."""

    file: Path
    fmi_version: int
    coupling: str
    instances: tuple[str, ...]  # scenario order; a Var's ``slave`` indexes this
    fmus: tuple[Path, ...]  # the FMU file of each instance
    order: tuple[int, ...]  # dependency order (slave indices): start values, init, doStep
    starts: tuple[tuple[Start, ...], ...]  # per position in ``order``: the scenario's, then new overrides
    init_links: tuple[tuple[Link, ...], ...]  # per position in ``order``: that FMU's inputs
    links: tuple[Link, ...]  # the loop's: in dependency order, then the feedback links
    n_ordered: int  # links[:n_ordered] in dependency order, links[n_ordered:] feedback
    record: tuple[Var, ...]
    signals: tuple[Signal, ...]
    start: float
    stop: float
    step: float
    every: int
    overrides: dict[str, float] = field(default_factory=dict)
    scenario_starts: dict[str, dict[str, float]] = field(default_factory=dict)  # per instance, file order
    times: np.ndarray = field(default_factory=lambda: np.zeros(1))  # communication points t_0 .. t_N, s
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # doStep sizes h_0 .. h_{N-1}, s
    record_at: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))  # recorded points n
    signal_values: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))  # [signal row, n]
    models: tuple[ModelInfo, ...] = ()
    signal_slopes: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))  # [signal row, n], unit/s
    signal_rows: tuple[tuple[int, str], ...] = ()  # per row: (index in ``signals``, "value" or "rate")
    event_slaves: tuple[int, ...] = ()  # slave indices, in ``order``, driven in FMI 3.0 event mode
    cut: bool = False  # steps end at signal breakpoints and at the event slaves' time events
    record_events: bool = False  # a row also at every event point between grid points

    @property
    def n_steps(self) -> int:
        return len(self.steps)

    @property
    def names(self) -> list[str]:
        """The recorded columns after ``time``."""
        return [v.ref for v in self.record]

    @property
    def dtype(self) -> np.dtype:
        return np.dtype([("time", "f8"), *[(n, "f8") for n in self.names]])

    def with_run(self, *, stop: float | None = None, step: float | None = None, every: int | None = None,
                 parameters: dict[str, float] | None = None) -> Plan:
        """This plan with another stop time, step, decimation or set of overrides (the sweep form)."""
        stop = self.stop if stop is None else float(stop)
        step = self.step if step is None else float(step)
        every = self.every if every is None else every
        changes: dict[str, object] = {}
        if parameters is not None and parameters != self.overrides:
            changes["overrides"] = dict(parameters)
            changes["starts"] = _starts(self.file, self.instances, self.models, self.order, self.scenario_starts,
                                        dict(parameters))
        if (stop, step, every) != (self.stop, self.step, self.every):
            times, steps, record_at = time_grid(self.file, self.start, stop, step, every,
                                                _breakpoints(self.signals) if self.cut else ())
            values, slopes = _signal_table(self.signals, self.signal_rows, times)
            changes.update(stop=stop, step=step, every=every, times=times, steps=steps, record_at=record_at,
                           signal_values=values, signal_slopes=slopes)
        return dataclasses.replace(self, **changes) if changes else self  # type: ignore[arg-type]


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


def time_grid(file: Path, start: float, stop: float, step: float, every: int = 1,
              breakpoints: tuple[float, ...] = ()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Communication points ``start + n step`` (from n: no drift) and the ``breakpoints`` between them (those
    within :func:`event_tol` of a grid point are that point), the step sizes, and the recorded points: every
    ``every``-th grid point and the last. Raises :class:`ScenarioError` when the step does not divide."""
    if not step > 0:
        raise ScenarioError(file, "scenario.step", f"step {step} must be > 0")
    if isinstance(every, bool) or int(every) != every or every < 1:
        raise ValueError(f"every = {every!r}: must be an integer >= 1")
    n_steps = round((stop - start) / step)
    if n_steps > MAX_STEPS:
        raise ScenarioError(file, "scenario.step", f"step {step} gives {n_steps:.3g} communication steps over stop - "
                                                   f"start = {stop - start}: at most {MAX_STEPS:.0e} (a larger step or "
                                                   f"a shorter run)")
    if abs(start + n_steps * step - stop) > 1e-9 * max(1.0, abs(stop)):
        raise ScenarioError(file, "scenario.step", f"step {step} does not divide stop - start = {stop - start}")
    grid = start + np.arange(n_steps + 1, dtype=np.float64) * step
    rec_grid = np.arange(0, n_steps + 1, int(every), dtype=np.int64)
    if rec_grid[-1] != n_steps:
        rec_grid = np.append(rec_grid, np.int64(n_steps))
    extra = sorted({float(b) for b in breakpoints if grid[0] < b < grid[-1]})
    if extra:
        pos = np.searchsorted(grid, extra)
        keep = [b for b, i in zip(extra, pos, strict=True)
                if abs(b - grid[i - 1]) > event_tol(b) and abs(grid[i] - b) > event_tol(b)]
        extra = [b for k, b in enumerate(keep) if k == 0 or b - keep[k - 1] > event_tol(b)]
    if not extra:
        return grid, np.full(n_steps, step, dtype=np.float64), rec_grid
    times = np.union1d(grid, np.asarray(extra, dtype=np.float64))
    at = np.searchsorted(times, grid)  # where the grid points went
    steps = np.diff(times)
    whole = at[1:] == at[:-1] + 1  # a grid interval with no breakpoint inside keeps the exact step
    steps[at[:-1][whole]] = step
    return times, steps, at[rec_grid].astype(np.int64)


def _breakpoints(signals: tuple[Signal, ...]) -> tuple[float, ...]:
    return tuple(b for sg in signals for b in sg.breakpoints())


def _signal_table(signals: tuple[Signal, ...], rows: tuple[tuple[int, str], ...],
                  times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per signal row: the value at each of ``times`` and the slope on [times[n], times[n+1]) (0 for held
    values and for rate rows, which are constant there)."""
    values = np.empty((len(rows), times.size), dtype=np.float64)
    slopes = np.zeros((len(rows), times.size), dtype=np.float64)
    for j, (k, kind) in enumerate(rows):
        sg = signals[k]
        rates = sg.rates_at(times)
        values[j] = rates if kind == "rate" else sg.values_at(times)
        if kind == "value" and sg.interpolation == "linear":
            slopes[j] = rates
    return values, slopes


def _rate_input(sc: Scenario, models: dict[str, ModelInfo], sg: Signal) -> str:
    """The input that takes a linear signal's slope: ``rate_to``, else ``<inst>.d<variable>`` if that FMU has
    such an input that nothing else drives, else none ("")."""
    if sg.interpolation != "linear":
        return ""
    if sg.rate_to:
        return sg.rate_to
    inst, name = sg.dst.split(".")
    cand = f"{inst}.d{name}"
    v = models[inst].vars.get(f"d{name}")
    driven = {c.dst for c in sc.connections} | {s.dst for s in sc.signals} | {s.rate_to for s in sc.signals}
    return cand if v is not None and v.causality == "input" and cand not in driven else ""


def _var(models: dict[str, ModelInfo], index: dict[str, int], sc: Scenario, ref: str, key: str) -> Var:
    inst, name = ref.split(".")
    m = models[inst]
    v: VarRef | None = m.vars.get(name)
    if v is None:
        raise ScenarioError(sc.file, key, f"{m.model_name} ({inst}) has no variable {name!r}")
    return Var(inst, index[inst], name, v.vr, v.type)


def _need(sc: Scenario, models: dict[str, ModelInfo], ref: str, key: str, causality: str) -> None:
    inst, name = ref.split(".")
    if models[inst].vars[name].causality != causality:
        raise ScenarioError(sc.file, key, f"{ref} is not an {causality}")


def _starts(file: Path, instances: tuple[str, ...], models: tuple[ModelInfo, ...], order: tuple[int, ...],
            scenario_starts: dict[str, dict[str, float]],
            overrides: dict[str, float]) -> tuple[tuple[Start, ...], ...]:
    """Start values per FMU in call order: the scenario's (file order), then overrides not among them."""
    index = {inst: i for i, inst in enumerate(instances)}
    per = {inst: dict(params) for inst, params in scenario_starts.items()}
    for ref, val in overrides.items():
        inst, name = ref.split(".")
        m = models[index[inst]]
        if name not in m.vars:
            raise ScenarioError(file, f"(override {ref})", f"{m.model_name} ({inst}) has no variable {name!r}")
        per[inst][name] = val  # an override keeps the scenario's place, else comes last
    out = []
    for k in order:
        inst, m = instances[k], models[k]
        out.append(tuple(Start(Var(inst, k, n, m.vars[n].vr, m.vars[n].type), float(val))
                         for n, val in per[inst].items()))
    return tuple(out)


def _loop_links(per_dst: dict[str, list[Link]], order: list[str]) -> tuple[list[Link], int]:
    """The loop's links: each FMU's (connections in file order, then signals) in dependency order, except
    feedback links (source at or after the destination in the order: it must be read once its own inputs
    are set, e.g. a sampled controller's fresh output into a plant), which come after all the others."""
    pos = {inst: i for i, inst in enumerate(order)}

    def late(dst: str, ln: Link) -> bool:
        return ln.src is not None and pos[ln.src.inst] >= pos[dst]

    ahead = [ln for inst in order for ln in per_dst[inst] if not late(inst, ln)]
    behind = [ln for inst in order for ln in per_dst[inst] if late(inst, ln)]
    return ahead + behind, len(ahead)


def default_record(sc: Scenario, models: dict[str, ModelInfo]) -> list[str]:
    """What is recorded without a ``[record]`` table: every Real output of every instance."""
    return [f"{i}.{v.name}" for i, m in models.items() for v in m.vars.values()
            if v.causality == "output" and v.type == "Real"]


def checked_variables(sc: Scenario) -> list[str]:
    """Every variable the scenario's ``[[checks]]`` name (recorded with ``record_checks``)."""
    needed: list[str] = []
    for c in sc.checks:
        needed.append(c.variable)
        needed += [v for v in c.options.values() if isinstance(v, str)]
    return list(dict.fromkeys(needed))


def scenario_models(sc: Scenario, fmi_version: int) -> dict[str, ModelInfo]:
    """The modelDescription of each instance's FMU (a :class:`ScenarioError` for an FMU not built)."""
    models = {}
    for inst, spec in sc.fmus.items():
        path = fmu_path(spec.fmu, fmi_version)
        if not path.exists():
            raise FmuNotBuiltError(path, sc.file, f"fmus.{inst}.fmu")
        try:
            models[inst] = model_info(path)
        except Exception as exc:  # not a ZIP, no or a broken modelDescription.xml: fmpy's (or zipfile's) reason
            raise ScenarioError(sc.file, f"fmus.{inst}.fmu",
                                f"{path} cannot be read as an FMU ({type(exc).__name__}: {exc})") from None
        if models[inst].md.coSimulation is None:
            raise ScenarioError(sc.file, f"fmus.{inst}.fmu", f"{path} is not a co-simulation FMU (no <CoSimulation>)")
    return models


def build_plan(sc: Scenario, fmi_version: int | None = None, parameters: dict[str, float] | None = None, *,
               stop: float | None = None, step: float | None = None, every: int = 1,
               coupling: str = "gauss-seidel", record: list[str] | None = None,
               record_extra: list[str] | None = None, record_checks: bool = False) -> Plan:
    """The plan of running ``sc`` (see the module docstring).

    Parameters
    ----------
    sc : the validated scenario
    fmi_version : 2 or 3 (default: the scenario's)
    parameters : start-value overrides ``{"instance.name": value}``, applied after the scenario's
    stop, step : end time and communication step [s] (default: the scenario's)
    every : record every ``every``-th communication point (and the last)
    coupling : ``"gauss-seidel"`` or ``"jacobi"``
    record : the recorded variables (default: the scenario's ``[record]``, else every Real output)
    record_extra : recorded besides those (e.g. a sweep's metric variables)
    record_checks : also record every variable the scenario's checks name
    """
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling = {coupling!r}: must be one of {', '.join(COUPLINGS)}")
    v = int(fmi_version or sc.fmi_version)
    models = scenario_models(sc, v)
    instances = tuple(sc.fmus)
    index = {inst: i for i, inst in enumerate(instances)}
    for i, c in enumerate(sc.connections):
        _var(models, index, sc, c.src, f"connections[{i}].from")
        _need(sc, models, c.src, f"connections[{i}].from", "output")
        _var(models, index, sc, c.dst, f"connections[{i}].to")
        _need(sc, models, c.dst, f"connections[{i}].to", "input")
    rate_refs: list[str] = []
    for i, sg in enumerate(sc.signals):
        _var(models, index, sc, sg.dst, f"signals[{i}].to")
        _need(sc, models, sg.dst, f"signals[{i}].to", "input")
        rate_refs.append(_rate_input(sc, models, sg))
        if rate_refs[-1]:
            _var(models, index, sc, rate_refs[-1], f"signals[{i}].rate_to")
            _need(sc, models, rate_refs[-1], f"signals[{i}].rate_to", "input")
    for i, c in enumerate(sc.checks):  # named by their own keys here, before they join the recorded names
        for key, ref in [("variable", c.variable), *((k, o) for k, o in c.options.items() if isinstance(o, str))]:
            _var(models, index, sc, ref, f"checks[{i}].{key}")
    names = list(record if record is not None else (sc.record or default_record(sc, models)))
    extra = [*(checked_variables(sc) if record_checks else []), *(record_extra or [])]
    names += [r for r in dict.fromkeys(extra) if r not in names]
    rec = tuple(_var(models, index, sc, r, f"record.variables[{i}]") for i, r in enumerate(names))
    for inst, spec in sc.fmus.items():
        for k in spec.parameters:
            _var(models, index, sc, f"{inst}.{k}", f"fmus.{inst}.parameters.{k}")
    overrides = dict(parameters or {})
    for ref in overrides:
        _var(models, index, sc, ref, f"(override {ref})")
    edges: set[tuple[str, str]] = set()
    for c in sc.connections:
        si, _ = c.src.split(".")
        di, dv = c.dst.split(".")
        if any(dv in deps for deps in models[di].feedthrough.values()):
            edges.add((si, di))
    order_names = dependency_order(list(instances), edges)
    per_dst: dict[str, list[Link]] = {i: [] for i in instances}
    for c in sc.connections:
        dst, src = _var(models, index, sc, c.dst, ""), _var(models, index, sc, c.src, "")
        per_dst[dst.inst].append(Link(dst, src))
    signal_rows: list[tuple[int, str]] = []
    for k, sg in enumerate(sc.signals):
        per_dst[sg.dst.split(".")[0]].append(Link(_var(models, index, sc, sg.dst, ""), None, len(signal_rows)))
        signal_rows.append((k, "value"))
        if rate_refs[k]:
            rv = _var(models, index, sc, rate_refs[k], "")
            per_dst[rv.inst].append(Link(rv, None, len(signal_rows)))
            signal_rows.append((k, "rate"))
    links, n_ordered = _loop_links(per_dst, order_names)
    t_stop = sc.stop if stop is None else float(stop)
    h = sc.step if step is None else float(step)
    signals = tuple(sc.signals)
    cut = all(bool(getattr(m.md.coSimulation, "canHandleVariableCommunicationStepSize", False))
              for m in models.values())
    event_slaves = tuple(index[i] for i in order_names if uses_event_mode(models[i].md))
    times, steps, record_at = time_grid(sc.file, sc.start, t_stop, h, every,
                                        _breakpoints(signals) if cut else ())
    rows = tuple(signal_rows)
    values, slopes = _signal_table(signals, rows, times)
    order = tuple(index[i] for i in order_names)
    model_tuple = tuple(models[i] for i in instances)
    scenario_starts = {inst: dict(spec.parameters) for inst, spec in sc.fmus.items()}
    plan = Plan(file=sc.file, fmi_version=v, coupling=coupling, instances=instances,
                fmus=tuple(m.path for m in model_tuple), order=order,
                starts=_starts(sc.file, instances, model_tuple, order, scenario_starts, overrides),
                init_links=tuple(tuple(per_dst[i]) for i in order_names), links=tuple(links),
                n_ordered=n_ordered, record=rec, signals=signals, start=sc.start, stop=t_stop, step=h,
                every=int(every), overrides=overrides, scenario_starts=scenario_starts, times=times, steps=steps,
                record_at=record_at, signal_values=values, models=model_tuple, signal_slopes=slopes,
                signal_rows=rows, event_slaves=event_slaves, cut=cut, record_events=sc.record_events)
    return plan
