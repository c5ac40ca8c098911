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
    fmu = "FloatingOscillator"     # one of ours (build/fmus/fmi<v>/<Name>.fmu) or a path to any .fmu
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

import bisect
import csv
import difflib
import io
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

CHECK_KINDS = ("at_time", "final", "max_abs", "min", "max", "equal")
SWEEP_MODES = ("grid", "monte_carlo")
METRIC_KINDS = ("final", "initial", "min", "max", "max_abs", "mean", "rms", "at", "checks_failed")
DISTRIBUTIONS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std")}
MAX_SWEEP_POINTS = 10_000_000  # rows stream to disk (frictionfmu.sinks): the bound only catches typos


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the file, the key and the problem."""

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file, self.key, self.problem = str(file), key, problem
        super().__init__(f"{file}: {key}: {problem}")


@dataclass(frozen=True)
class FmuSpec:
    instance: str
    fmu: str
    parameters: dict[str, float]


@dataclass(frozen=True)
class Connection:
    src: str  # "instance.variable"
    dst: str


INTERPOLATIONS = ("hold", "linear")


@dataclass(frozen=True)
class Signal:
    """A time table driving an input: held values (``hold``) or straight segments (``linear``).

    A time within ``1e-12 max(1, |t|)`` [s] before a breakpoint counts as at it (the segment that starts
    there), so a communication point computed with round-off lands in the right segment.
    """

    dst: str
    times: tuple[float, ...]
    values: tuple[float, ...]
    interpolation: str = "hold"
    rate_to: str = ""  # "instance.variable" for the slope of a linear signal; "" = the engine's default

    def segment(self, t: float) -> int:
        """Index i of the segment [times[i], times[i+1]) holding t; -1 before the first time."""
        return bisect.bisect_right(self.times, t + 1e-12 * max(1.0, abs(t))) - 1  # times strictly increase

    def value(self, t: float) -> float:
        """The value at time t [s]: held, values[i] for times[i] <= t < times[i+1], or (``linear``)
        values[i] + rate(t) (t - times[i]); the first value before times[0], the last after times[-1]."""
        i = self.segment(t)
        if i < 0:
            return self.values[0]
        if self.interpolation == "hold" or i + 1 >= len(self.times):
            return self.values[i]
        return self.values[i] + self.rate(t) * (t - self.times[i])

    def rate(self, t: float) -> float:
        """The slope [unit/s] of the segment holding t (0 for held values and outside the table)."""
        i = self.segment(t)
        if self.interpolation == "hold" or i < 0 or i + 1 >= len(self.times):
            return 0.0
        return (self.values[i + 1] - self.values[i]) / (self.times[i + 1] - self.times[i])

    def values_at(self, t: np.ndarray) -> np.ndarray:
        """:meth:`value` at each of the times ``t`` [s]: the table a plan gives both engines
        (:attr:`frictionfmu.plan.Plan.signal_values`), so the signal rule stays here, in one place."""
        return np.array([self.value(float(x)) for x in np.asarray(t, dtype=np.float64)], dtype=np.float64)

    def rates_at(self, t: np.ndarray) -> np.ndarray:
        """:meth:`rate` at each of the times ``t`` [s] (the plan's slope rows)."""
        return np.array([self.rate(float(x)) for x in np.asarray(t, dtype=np.float64)], dtype=np.float64)

    def breakpoints(self) -> tuple[float, ...]:
        """Where the signal (held) or its slope (linear) may jump: the table's times [s]."""
        return self.times


@dataclass(frozen=True)
class Check:
    name: str
    kind: str
    variable: str
    options: dict[str, Any]


@dataclass(frozen=True)
class SweepParameter:
    """One swept start value: explicit ``values`` (a grid axis) or a ``distribution`` with its options."""

    ref: str  # "instance.variable"
    values: tuple[float, ...] = ()
    distribution: str = ""
    options: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Metric:
    """What a sweep records per run: ``kind(variable)``, ``at(variable, time)`` or ``checks_failed``."""

    name: str  # as written in the file, the column name of the results table
    kind: str
    variable: str = ""
    time: float = 0.0


@dataclass(frozen=True)
class SweepSpec:
    """A validated ``[sweep]`` table."""

    mode: str
    parameters: tuple[SweepParameter, ...]
    metrics: tuple[Metric, ...]
    samples: int = 0
    seed: int = 0

    def size(self) -> int:
        """Number of runs: the grid's product of axis lengths, or the Monte Carlo sample count."""
        if self.mode == "monte_carlo":
            return self.samples
        return math.prod(len(p.values) for p in self.parameters)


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


def _type_name(t: type | tuple[type, ...]) -> str:
    ts = t if isinstance(t, tuple) else (t,)
    return " or ".join({int: "integer", float: "number", str: "string", bool: "boolean", list: "array",
                        dict: "table"}[x] for x in ts)


class _Reader:
    """Typed access to one TOML table, recording which keys were used."""

    def __init__(self, file: Path, table: Any, prefix: str) -> None:
        self.file, self.prefix = file, prefix
        if not isinstance(table, dict):
            raise ScenarioError(file, prefix, f"must be a table, got {type(table).__name__}")
        self.table = table

    def key(self, k: str) -> str:
        return f"{self.prefix}.{k}" if self.prefix else k

    def get(self, k: str, t: type | tuple[type, ...], default: Any = ..., check: Any = None,
            allowed: str = "") -> Any:
        if k not in self.table:
            if default is ...:
                raise ScenarioError(self.file, self.key(k), "is required")
            return default
        v = self.table[k]
        ts = t if isinstance(t, tuple) else (t,)
        ok = isinstance(v, ts) and not (isinstance(v, bool) and bool not in ts)
        if float in ts and isinstance(v, int) and not isinstance(v, bool):
            if not _finite_number(v):  # TOML integers are unbounded in tomllib
                raise ScenarioError(self.file, self.key(k),
                                    f"must be finite, got an integer of {v.bit_length()} bits")
            v, ok = float(v), True
        if not ok:
            raise ScenarioError(self.file, self.key(k),
                                f"must be a {_type_name(t)}, got {type(v).__name__} {v!r}")
        if isinstance(v, float) and not math.isfinite(v):
            raise ScenarioError(self.file, self.key(k), f"must be finite, got {v}")
        if check is not None and not check(v):
            raise ScenarioError(self.file, self.key(k), f"value {v!r} is out of range: {allowed}")
        return v

    def only(self, *keys: str) -> None:
        unknown = sorted(set(self.table) - set(keys))
        if unknown:

            hints = []
            for u in unknown:
                close = difflib.get_close_matches(u, keys, n=1)
                hints.append(f"{u!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
            raise ScenarioError(self.file, self.key(unknown[0]),
                                f"unknown key {', '.join(hints)}; allowed: {', '.join(keys)}")


def _finite_number(x: Any) -> bool:
    """A finite int or float, not a bool, and for an int, one that converts to a float."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _ref(file: Path, key: str, s: str, instances: set[str]) -> str:
    parts = s.split(".")
    if len(parts) != 2 or not all(p.isidentifier() for p in parts):
        raise ScenarioError(file, key, f"{s!r} must be 'instance.variable'")
    if parts[0] not in instances:
        raise ScenarioError(file, key, f"{s!r} names an unknown FMU instance {parts[0]!r}; "
                                       f"instances: {', '.join(sorted(instances))}")
    return s


def parse(data: dict[str, Any], file: Path) -> Scenario:
    """Validate a TOML document into a :class:`Scenario`."""
    top = _Reader(file, data, "")
    top.only("scenario", "fmus", "connections", "signals", "record", "checks", "analysis", "sweep")
    sc = _Reader(file, top.get("scenario", dict), "scenario")
    sc.only("name", "description", "paper", "start", "stop", "step", "fmi_version")
    name = sc.get("name", str, check=lambda s: s.replace("_", "").replace("-", "").isalnum(),
                  allowed="letters, digits, '_' and '-' only")
    start = sc.get("start", float, 0.0)
    stop = sc.get("stop", float, check=lambda x: x > start, allowed=f"must be > start = {start}")
    step = sc.get("step", float, check=lambda x: 0 < x <= stop - start,
                  allowed=f"must satisfy 0 < step <= stop - start = {stop - start}")
    fmi_version = sc.get("fmi_version", int, 2, check=lambda v: v in (2, 3), allowed="must be 2 or 3")

    fmus_t = _Reader(file, top.get("fmus", dict), "fmus")
    if not fmus_t.table:
        raise ScenarioError(file, "fmus", "needs at least one FMU instance")
    fmus: dict[str, FmuSpec] = {}
    for inst, t in fmus_t.table.items():
        if not inst.isidentifier():
            raise ScenarioError(file, f"fmus.{inst}", "instance name must be an identifier")
        r = _Reader(file, t, f"fmus.{inst}")
        r.only("fmu", "parameters")
        fmu = r.get("fmu", str)
        pr = _Reader(file, r.get("parameters", dict, {}), f"fmus.{inst}.parameters")
        params: dict[str, float] = {}
        for k in pr.table:
            params[k] = float(pr.get(k, (float, bool)))
        fmus[inst] = FmuSpec(inst, fmu, params)
    instances = set(fmus)

    connections: list[Connection] = []
    conns = top.get("connections", list, [])
    dsts: set[str] = set()
    for i, c in enumerate(conns):
        r = _Reader(file, c, f"connections[{i}]")
        r.only("from", "to")
        src = _ref(file, r.key("from"), r.get("from", str), instances)
        dst = _ref(file, r.key("to"), r.get("to", str), instances)
        if dst in dsts:
            raise ScenarioError(file, r.key("to"), f"input {dst!r} is connected twice")
        dsts.add(dst)
        connections.append(Connection(src, dst))

    signals: list[Signal] = []
    for i, s in enumerate(top.get("signals", list, [])):
        sig = _parse_signal(file, _Reader(file, s, f"signals[{i}]"), instances)
        for key, ref in (("to", sig.dst), ("rate_to", sig.rate_to)):
            if ref and ref in dsts:
                raise ScenarioError(file, f"signals[{i}].{key}", f"input {ref!r} is already driven")
            if ref:
                dsts.add(ref)
        signals.append(sig)

    rec = _Reader(file, top.get("record", dict, {}), "record")
    rec.only("variables", "events")
    record_events = rec.get("events", bool, False)
    record = [
        _ref(file, f"record.variables[{i}]", v, instances) if isinstance(v, str)
        else _bad(file, f"record.variables[{i}]", "must be a string 'instance.variable'")
        for i, v in enumerate(rec.get("variables", list, []))
    ]

    checks: list[Check] = []
    for i, c in enumerate(top.get("checks", list, [])):
        r = _Reader(file, c, f"checks[{i}]")
        kind = r.get("kind", str, check=lambda k: k in CHECK_KINDS, allowed=f"must be one of {CHECK_KINDS}")
        allowed_keys = {"at_time": ("time", "expected", "tol"), "final": ("expected", "tol"),
                        "max_abs": ("t0", "t1", "reference", "bound"), "min": ("t0", "t1", "bound"),
                        "max": ("t0", "t1", "bound"), "equal": ("other", "tol")}[kind]
        r.only("name", "kind", "variable", *allowed_keys)
        variable = _ref(file, r.key("variable"), r.get("variable", str), instances)
        opts: dict[str, Any] = {}
        for k in allowed_keys:
            if k in r.table:
                v = r.get(k, (float, str))
                if isinstance(v, str):
                    _ref(file, r.key(k), v, instances)
                opts[k] = v
        for k in ("tol", "bound"):
            if k in opts and isinstance(opts[k], float) and opts[k] < 0 and k == "tol":
                raise ScenarioError(file, r.key(k), f"value {opts[k]} is out of range: must be >= 0")
        checks.append(Check(r.get("name", str, f"{kind} {variable}"), kind, variable, opts))

    analysis = top.get("analysis", dict, {})
    if analysis:
        _Reader(file, analysis, "analysis").get("kind", str)
    sweep = top.get("sweep", dict, {})
    sweep_spec = _parse_sweep(file, sweep, instances) if sweep else None
    return Scenario(file=file, name=name, description=sc.get("description", str, ""),
                    paper=sc.get("paper", str, ""), start=start, stop=stop, step=step,
                    fmi_version=fmi_version,
                    fmus=fmus, connections=connections, signals=signals, record=record, checks=checks,
                    analysis=analysis, sweep=sweep, raw=data, sweep_spec=sweep_spec, record_events=record_events)


def _parse_signal(file: Path, r: _Reader, instances: set[str]) -> Signal:
    """One ``[[signals]]`` table: inline times/values or a CSV file, held or linear."""
    r.only("to", "times", "values", "file", "column", "time_column", "interpolation", "rate_to")
    dst = _ref(file, r.key("to"), r.get("to", str), instances)
    interp = r.get("interpolation", str, "hold", check=lambda v: v in INTERPOLATIONS,
                   allowed=f"must be one of {', '.join(INTERPOLATIONS)}")
    rate_to = r.get("rate_to", str, "")
    if rate_to:
        if interp != "linear":
            raise ScenarioError(file, r.key("rate_to"), 'only applies to interpolation = "linear"')
        _ref(file, r.key("rate_to"), rate_to, instances)
        if rate_to == dst:
            raise ScenarioError(file, r.key("rate_to"), f"{rate_to!r} is the signal's own input")
    if "file" in r.table:
        for k in ("times", "values"):
            if k in r.table:
                raise ScenarioError(file, r.key(k), "give either file (with column) or times and values")
        times, values = read_signal_csv(file, r.key("file"), r.get("file", str), r.get("column", str),
                                        r.get("time_column", str, "time"))
    else:
        for k in ("column", "time_column"):
            if k in r.table:
                raise ScenarioError(file, r.key(k), "only applies to a signal read from a file")
        t_raw, v_raw = r.get("times", list), r.get("values", list)
        if not t_raw or len(t_raw) != len(v_raw):
            raise ScenarioError(file, r.key("values"), "times and values must be non-empty and of equal length")
        for j, x in enumerate([*t_raw, *v_raw]):
            if not _finite_number(x):
                raise ScenarioError(file, r.key("times" if j < len(t_raw) else "values"),
                                    f"entries must be finite numbers, got {x!r}")
        times, values = tuple(map(float, t_raw)), tuple(map(float, v_raw))
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ScenarioError(file, r.key("times"), "must be strictly increasing")
    return Signal(dst, times, values, interp, rate_to)


def read_signal_csv(scenario_file: Path, key: str, name: str, column: str,
                    time_column: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Times and values of one signal from a CSV file (path relative to the scenario file): a header row
    naming the columns, then one row of numbers per sample, times strictly increasing. Errors name the
    scenario file, the key, the CSV file and the row (row 1 is the header)."""
    path = Path(name) if Path(name).is_absolute() else Path(scenario_file).parent / name
    where = f"{path}"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(scenario_file, key, f"{where} cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(scenario_file, key, f"{where} is not UTF-8 text (byte {exc.start})") from None
    rows = list(csv.reader(io.StringIO(text)))
    while rows and not any(c.strip() for c in rows[-1]):
        rows.pop()
    if not rows:
        raise ScenarioError(scenario_file, key, f"{where} is empty: it needs a header row naming the columns")
    header = [c.strip() for c in rows[0]]
    cols = {}
    for what, col in (("time_column", time_column), ("column", column)):
        if col not in header:
            raise ScenarioError(scenario_file, key.rsplit(".", 1)[0] + f".{what}",
                                f"{where}: row 1 (header) has no column {col!r}; columns: {', '.join(header)}")
        cols[what] = header.index(col)
    times: list[float] = []
    values: list[float] = []
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ScenarioError(scenario_file, key, f"{where}: row {n} has {len(row)} fields, the header "
                                                    f"{len(header)}")
        pair = []
        for what in ("time_column", "column"):
            cell = row[cols[what]].strip()
            try:
                x = float(cell)
            except ValueError:
                x = math.nan
                cell = cell or "(empty)"
            if not math.isfinite(x):
                raise ScenarioError(scenario_file, key, f"{where}: row {n}, column {header[cols[what]]!r}: "
                                                        f"{cell!r} is not a finite number")
            pair.append(x)
        if times and not pair[0] > times[-1]:
            raise ScenarioError(scenario_file, key, f"{where}: row {n}: time {pair[0]!r} is not greater than "
                                                    f"the previous row's {times[-1]!r} (times must increase)")
        times.append(pair[0])
        values.append(pair[1])
    if not times:
        raise ScenarioError(scenario_file, key, f"{where} has a header but no data rows")
    return tuple(times), tuple(values)


def _parse_metric(file: Path, key: str, text: Any, instances: set[str]) -> Metric:
    """``kind(instance.variable)``, ``at(instance.variable, time)`` or ``checks_failed``."""
    if not isinstance(text, str):
        raise ScenarioError(file, key, f"must be a string such as 'final(plant.x)', got {text!r}")
    s = text.replace(" ", "")
    if s == "checks_failed":
        return Metric(text, "checks_failed")
    kind, sep, rest = s.partition("(")
    if not sep or not rest.endswith(")"):
        raise ScenarioError(file, key, f"{text!r} must read kind(instance.variable) with kind one of "
                                       f"{', '.join(METRIC_KINDS)}")
    if kind not in METRIC_KINDS:
        raise ScenarioError(file, key, f"{text!r}: unknown metric {kind!r}; known: {', '.join(METRIC_KINDS)}")
    args = rest[:-1].split(",")
    if kind == "at":
        if len(args) != 2:
            raise ScenarioError(file, key, f"{text!r}: 'at' takes a variable and a time, at(plant.x, 0.5)")
        try:
            t = float(args[1])
        except ValueError:
            raise ScenarioError(file, key, f"{text!r}: time {args[1]!r} is not a number") from None
        if not math.isfinite(t):
            raise ScenarioError(file, key, f"{text!r}: time must be finite")
        return Metric(text, kind, _ref(file, key, args[0], instances), t)
    if len(args) != 1:
        raise ScenarioError(file, key, f"{text!r}: {kind!r} takes one variable, {kind}(plant.x)")
    return Metric(text, kind, _ref(file, key, args[0], instances))


def _parse_sweep_parameter(file: Path, key: str, table: Any, ref: str, mode: str) -> SweepParameter:
    r = _Reader(file, table, key)
    if mode == "grid":
        if "values" in r.table:
            r.only("values")
            vals = r.get("values", list, check=lambda v: len(v) > 0, allowed="must not be empty")
            for j, x in enumerate(vals):
                if not _finite_number(x):
                    raise ScenarioError(file, f"{key}.values[{j}]", f"must be a finite number, got {x!r}")
            return SweepParameter(ref, tuple(float(x) for x in vals))
        if "distribution" in r.table:
            raise ScenarioError(file, f"{key}.distribution",
                                "a distribution needs mode = \"monte_carlo\"; "
                                "a grid takes values or start/stop/num")
        r.only("start", "stop", "num", "scale")
        scale = r.get("scale", str, "linear", check=lambda v: v in ("linear", "log"),
                      allowed="must be 'linear' or 'log'")
        start = r.get("start", float, check=(lambda v: v > 0) if scale == "log" else None,
                      allowed="must be > 0 for scale = 'log'")
        stop = r.get("stop", float, check=(lambda v: v > 0) if scale == "log" else None,
                     allowed="must be > 0 for scale = 'log'")
        num = r.get("num", int, check=lambda v: 1 <= v <= MAX_SWEEP_POINTS,
                    allowed=f"must satisfy 1 <= num <= {MAX_SWEEP_POINTS}")
        if num == 1:
            values: list[float] = [start]
        elif scale == "log":
            values = [start * (stop / start) ** (i / (num - 1)) for i in range(num)]
        else:
            values = [start + (stop - start) * i / (num - 1) for i in range(num)]
        return SweepParameter(ref, tuple(values), options={"start": start, "stop": stop, "num": float(num)})
    if "distribution" not in r.table:
        raise ScenarioError(file, f"{key}.distribution",
                            f"is required in mode = \"monte_carlo\" (one of {', '.join(DISTRIBUTIONS)})")
    dist = r.get("distribution", str, check=lambda v: v in DISTRIBUTIONS,
                 allowed=f"must be one of {', '.join(DISTRIBUTIONS)}")
    names = DISTRIBUTIONS[dist]
    r.only("distribution", *names)
    opts = {n: r.get(n, float) for n in names}
    if dist in ("uniform", "loguniform") and not opts["low"] < opts["high"]:
        raise ScenarioError(file, f"{key}.high", f"value {opts['high']} is out of range: must be > low = "
                                                 f"{opts['low']}")
    if dist == "loguniform" and opts["low"] <= 0:
        raise ScenarioError(file, f"{key}.low",
                            f"value {opts['low']} is out of range: must be > 0 for loguniform")
    if dist == "normal" and opts["std"] < 0:
        raise ScenarioError(file, f"{key}.std", f"value {opts['std']} is out of range: must be >= 0")
    return SweepParameter(ref, distribution=dist, options=opts)


def _parse_sweep(file: Path, table: dict[str, Any], instances: set[str]) -> SweepSpec:
    """Validate the ``[sweep]`` table (schema in the module docstring)."""
    r = _Reader(file, table, "sweep")
    r.only("mode", "samples", "seed", "metrics", "parameters")
    mode = r.get("mode", str, check=lambda v: v in SWEEP_MODES,
                 allowed=f"must be one of {', '.join(SWEEP_MODES)}")
    if mode == "grid":
        for k in ("samples", "seed"):
            if k in r.table:
                raise ScenarioError(file, f"sweep.{k}", "only applies to mode = \"monte_carlo\"")
    samples = 0
    if mode == "monte_carlo":
        samples = r.get("samples", int, check=lambda v: 1 <= v <= MAX_SWEEP_POINTS,
                        allowed=f"must satisfy 1 <= samples <= {MAX_SWEEP_POINTS}")
    seed = r.get("seed", int, 0, check=lambda v: v >= 0, allowed="must be >= 0")
    pr = _Reader(file, r.get("parameters", dict), "sweep.parameters")
    if not pr.table:
        raise ScenarioError(file, "sweep.parameters", "needs at least one swept parameter")
    params = tuple(_parse_sweep_parameter(file, f'sweep.parameters."{ref}"', t,
                                          _ref(file, f'sweep.parameters."{ref}"', ref, instances), mode)
                   for ref, t in pr.table.items())
    metrics_raw = r.get("metrics", list, check=lambda v: len(v) > 0, allowed="must name at least one metric")
    metrics = tuple(_parse_metric(file, f"sweep.metrics[{i}]", m, instances)
                    for i, m in enumerate(metrics_raw))
    seen: set[str] = set()
    for i, m in enumerate(metrics):
        if m.name in seen or m.name in pr.table or m.name == "error":
            raise ScenarioError(file, f"sweep.metrics[{i}]", f"{m.name!r} names a column twice")
        seen.add(m.name)
    spec = SweepSpec(mode, params, metrics, samples, seed)
    if spec.size() > MAX_SWEEP_POINTS:
        raise ScenarioError(file, "sweep.parameters", f"the grid has {spec.size()} points, more than "
                                                      f"{MAX_SWEEP_POINTS}")
    return spec


def _bad(file: Path, key: str, problem: str) -> str:
    raise ScenarioError(file, key, problem)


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
