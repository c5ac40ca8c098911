"""Scenario files: the papers' cases as data (TOML), validated into typed objects.

Schema (every key is checked; unknown keys, wrong types and out-of-range values are rejected with a
:class:`ScenarioError` naming the file, the key and the problem)::

    [scenario]
    name = "fig3"                  # str, required: results go to results/<name>/
    description = "..."            # str
    paper = "kim_singh_2005"       # str
    start = 0.0                    # float [s], finite
    stop = 1.0                     # float [s], > start
    step = 1e-3                    # float [s], communication step, 0 < step <= stop - start
    fmi_version = 2                # 2 or 3 (the CLI can override)

    [fmus.<instance>]              # one table per FMU instance (instance: identifier)
    fmu = "FloatingOscillator"     # one of ours (build/fmus/fmi<v>/<Name>.fmu) or a path to any .fmu file,
                                   # relative to this file's folder (it must exist)
    parameters = { m1 = 80.0 }     # start values set before initialization: name = number or bool

    [[connections]]                # output -> input, "instance.variable"
    from = "ctrl.u"
    to = "plant.u"

    [[signals]]                    # a time table driving an input
    to = "plant.u"
    times = [0.0, 0.5]             # [s], strictly increasing
    values = [0.0, 100.0]
    interpolation = "hold"         # "hold" (default): values[i] on [times[i], times[i+1]); "linear": straight
                                   # segments between the points; both hold the first/last value outside
    rate_to = "plant.du"           # linear only, optional: the input that takes the segment's slope [unit/s]
                                   # (default: the input named d<variable> of the same FMU, if it has one)
    # or, instead of times/values, a table from a CSV file (a header row naming the columns, then numbers):
    # file = "trace.csv"           # relative to the scenario file
    # column = "force"             # the values' column
    # time_column = "time"         # the times' column (default "time")

    [record]
    variables = ["plant.x1"]       # recorded at every communication point (default: every output)
    events = false                 # also a row at every time event between them (FMI 3 event mode)

    [[checks]]                     # see frictionfmu.checks for the kinds
    name = "x1 reaches d"
    kind = "at_time"
    variable = "plant.x1"
    time = "ctrl.Tf"               # a number or a recorded variable (its final value)
    expected = 0.1                 # a number or a recorded variable (its final value)
    tol = 1e-9

    [analysis]                     # optional: a paper-specific study run by `frictionfmu run`
    kind = "..."                   # name registered in frictionfmu.analyses; other keys are its options

    [sweep]                        # optional: a parameter study run by `frictionfmu sweep`
    mode = "grid"                  # "grid": every combination of the parameters' values (Cartesian
                                   # product); "monte_carlo": `samples` independent random draws
    samples = 200                  # int >= 1, monte_carlo only: number of draws
    seed = 0                       # int >= 0, monte_carlo only: numpy.random.default_rng(seed)
    metrics = ["final(plant.x)", "max_abs(plant.v)", "at(plant.x, 0.5)", "checks_failed"]

    [sweep.parameters."ctrl.kp"]   # one table per swept start value, "instance.variable"
    values = [0.1, 0.2, 0.5]       # grid: an explicit list, or
    # start = 0.1, stop = 1.0, num = 10, scale = "linear" | "log"   (numpy linspace / geomspace)
    # monte_carlo: distribution = "uniform" (low, high) | "loguniform" (0 < low < high)
    #              | "normal" (mean, std >= 0)

Sweep metrics are what each run records (the results table has one column per metric, besides the
parameters and ``error``): ``final(v)``, ``initial(v)``, ``min(v)``, ``max(v)``, ``max_abs(v)``,
``mean(v)`` (time average, trapezoidal), ``rms(v)``, ``at(v, t)`` (at the first communication point at or
after ``t`` [s]) of a variable ``v = "instance.variable"``, and ``checks_failed`` (how many of the
scenario's ``[[checks]]`` fail for that point). A grid may have at most ``MAX_SWEEP_POINTS`` points.
"""


from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .scenario_reader import ScenarioError, TableReader, fail, instance_ref, within_run
from .signals import INTERPOLATIONS, Signal, parse_signal, read_signal_csv
from .sweep_spec import (
    DISTRIBUTIONS,
    MAX_SWEEP_POINTS,
    METRIC_KINDS,
    SWEEP_MODES,
    Metric,
    SweepParameter,
    SweepSpec,
    parse_sweep,
)

__all__ = [
    "CHECK_KINDS",
    "DISTRIBUTIONS",
    "INTERPOLATIONS",
    "MAX_SWEEP_POINTS",
    "METRIC_KINDS",
    "SWEEP_MODES",
    "Check",
    "Connection",
    "FmuSpec",
    "Metric",
    "Scenario",
    "ScenarioError",
    "Signal",
    "SweepParameter",
    "SweepSpec",
    "discover",
    "load",
    "parse",
    "read_signal_csv",
]

CHECK_KINDS = ("at_time", "final", "max_abs", "min", "max", "equal")


@dataclass(frozen=True)
class FmuSpec:
    """One ``[fmus.<instance>]`` table: the FMU (one of ours by name, or a path) and its start values."""

    instance: str
    fmu: str
    parameters: dict[str, float]


@dataclass(frozen=True)
class Connection:
    """One ``[[connections]]`` entry: an output feeding an input."""

    src: str  # "instance.variable"
    dst: str


@dataclass(frozen=True)
class Check:
    """One ``[[checks]]`` entry: its kind (:data:`CHECK_KINDS`, evaluated by :mod:`frictionfmu.checks`) and options."""

    name: str
    kind: str
    variable: str
    options: dict[str, Any]


@dataclass
class Scenario:
    """A validated scenario. ``file`` is where it came from (for error messages)."""

    file: Path
    name: str
    description: str
    paper: str
    start: float
    stop: float
    step: float
    fmi_version: int
    fmus: dict[str, FmuSpec]
    connections: list[Connection]
    signals: list[Signal]
    record: list[str]
    checks: list[Check]
    analysis: dict[str, Any] = field(default_factory=dict)
    sweep: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)
    sweep_spec: SweepSpec | None = None
    record_events: bool = False

    def error(self, key: str, problem: str) -> ScenarioError:
        return ScenarioError(self.file, key, problem)


def _fmu_ref(file: Path, key: str, ref: str) -> str:
    """An FMU reference as the scenario means it: one of ours by name, or a ``.fmu`` file; a relative path
    starts at the scenario file's folder (wherever the tools run from) and becomes absolute here."""
    if Path(ref).suffix != ".fmu":
        return ref
    p = Path(ref).expanduser()
    if not p.is_absolute():
        p = (Path(file).resolve().parent / p).resolve()
    if not p.is_file():
        how = "" if Path(ref).is_absolute() else f" ({ref!r} is relative to the scenario file's folder)"
        what = "is a folder, not an FMU file" if p.is_dir() else "does not exist"
        raise ScenarioError(file, key, f"{p} {what}{how}")
    return str(p)


def parse(data: dict[str, Any], file: Path) -> Scenario:
    """Validate a TOML document into a :class:`Scenario`."""
    top = TableReader(file, data, "")
    top.only("scenario", "fmus", "connections", "signals", "record", "checks", "analysis", "sweep")
    sc = TableReader(file, top.get("scenario", dict), "scenario")
    sc.only("name", "description", "paper", "start", "stop", "step", "fmi_version")
    name = sc.get("name", str, check=lambda s: s.replace("_", "").replace("-", "").isalnum(),
                  allowed="letters, digits, '_' and '-' only")
    start = sc.get("start", float, 0.0)
    stop = sc.get("stop", float, check=lambda x: x > start, allowed=f"must be > start = {start}")
    step = sc.get("step", float, check=lambda x: 0 < x <= stop - start,
                  allowed=f"must satisfy 0 < step <= stop - start = {stop - start}")
    fmi_version = sc.get("fmi_version", int, 2, check=lambda v: v in (2, 3), allowed="must be 2 or 3")

    fmus_t = TableReader(file, top.get("fmus", dict), "fmus")
    if not fmus_t.table:
        raise ScenarioError(file, "fmus", "needs at least one FMU instance")
    fmus: dict[str, FmuSpec] = {}
    for inst, t in fmus_t.table.items():
        if not inst.isidentifier():
            raise ScenarioError(file, f"fmus.{inst}", "instance name must be an identifier")
        r = TableReader(file, t, f"fmus.{inst}")
        r.only("fmu", "parameters")
        fmu = _fmu_ref(file, f"fmus.{inst}.fmu", r.get("fmu", str))
        pr = TableReader(file, r.get("parameters", dict, {}), f"fmus.{inst}.parameters")
        params: dict[str, float] = {}
        for k in pr.table:
            params[k] = float(pr.get(k, (float, bool)))
        fmus[inst] = FmuSpec(inst, fmu, params)
    instances = set(fmus)

    connections: list[Connection] = []
    conns = top.get("connections", list, [])
    dsts: set[str] = set()
    for i, c in enumerate(conns):
        r = TableReader(file, c, f"connections[{i}]")
        r.only("from", "to")
        src = instance_ref(file, r.key("from"), r.get("from", str), instances)
        dst = instance_ref(file, r.key("to"), r.get("to", str), instances)
        if dst in dsts:
            raise ScenarioError(file, r.key("to"), f"input {dst!r} is connected twice")
        dsts.add(dst)
        connections.append(Connection(src, dst))

    signals: list[Signal] = []
    for i, s in enumerate(top.get("signals", list, [])):
        sig = parse_signal(file, TableReader(file, s, f"signals[{i}]"), instances)
        for key, ref in (("to", sig.dst), ("rate_to", sig.rate_to)):
            if ref and ref in dsts:
                raise ScenarioError(file, f"signals[{i}].{key}", f"input {ref!r} is already driven")
            if ref:
                dsts.add(ref)
        signals.append(sig)

    rec = TableReader(file, top.get("record", dict, {}), "record")
    rec.only("variables", "events")
    record_events = rec.get("events", bool, False)
    record = [
        instance_ref(file, f"record.variables[{i}]", v, instances) if isinstance(v, str)
        else fail(file, f"record.variables[{i}]", "must be a string 'instance.variable'")
        for i, v in enumerate(rec.get("variables", list, []))
    ]

    checks: list[Check] = []
    for i, c in enumerate(top.get("checks", list, [])):
        r = TableReader(file, c, f"checks[{i}]")
        kind = r.get("kind", str, check=lambda k: k in CHECK_KINDS, allowed=f"must be one of {CHECK_KINDS}")
        allowed_keys = {"at_time": ("time", "expected", "tol"), "final": ("expected", "tol"),
                        "max_abs": ("t0", "t1", "reference", "bound"), "min": ("t0", "t1", "bound"),
                        "max": ("t0", "t1", "bound"), "equal": ("other", "tol")}[kind]
        r.only("name", "kind", "variable", *allowed_keys)
        variable = instance_ref(file, r.key("variable"), r.get("variable", str), instances)
        opts: dict[str, Any] = {}
        for k in allowed_keys:
            if k in r.table:
                v = r.get(k, (float, str))
                if isinstance(v, str):
                    instance_ref(file, r.key(k), v, instances)
                elif k in ("time", "t0", "t1"):
                    within_run(file, r.key(k), v, start, stop)
                opts[k] = v
        for k in ("tol", "bound"):
            if k in opts and isinstance(opts[k], float) and opts[k] < 0 and k == "tol":
                raise ScenarioError(file, r.key(k), f"value {opts[k]} is out of range: must be >= 0")
        checks.append(Check(r.get("name", str, f"{kind} {variable}"), kind, variable, opts))

    analysis = top.get("analysis", dict, {})
    if analysis:
        TableReader(file, analysis, "analysis").get("kind", str)
    sweep = top.get("sweep", dict, {})
    sweep_spec = parse_sweep(file, sweep, instances) if sweep else None
    for i, m in enumerate(sweep_spec.metrics if sweep_spec else ()):
        if m.kind == "at":
            within_run(file, f"sweep.metrics[{i}]", m.time, start, stop)
    return Scenario(file=file, name=name, description=sc.get("description", str, ""),
                    paper=sc.get("paper", str, ""), start=start, stop=stop, step=step,
                    fmi_version=fmi_version,
                    fmus=fmus, connections=connections, signals=signals, record=record, checks=checks,
                    analysis=analysis, sweep=sweep, raw=data, sweep_spec=sweep_spec, record_events=record_events)


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(p, "(file)", f"cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(p, "(file)", f"is not UTF-8 text: byte {exc.start} is {exc.object[exc.start]:#04x}") \
            from None
    try:
        data = tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or an integer literal of more than 4300 digits
        raise ScenarioError(p, "(syntax)", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(p, "(syntax)", "not valid TOML here: arrays or inline tables nested too deeply") \
            from None
    return parse(data, p)


def discover(root: str | Path) -> list[Path]:
    """Every scenario file under ``root`` (e.g. ``scenarios/``), sorted."""
    return sorted(Path(root).rglob("*.toml"))
