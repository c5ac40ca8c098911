"""Signals: time tables that drive FMU inputs (``[[signals]]`` of a scenario), held or linear, inline or read
from a CSV file. :class:`Signal` is the one rule for a signal's value and slope at a time (both engines take
it from :attr:`frictionfmu.plan.Plan.signal_values`)."""

from __future__ import annotations

import bisect
import csv
import io
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scenario_reader import ScenarioError, TableReader, finite_number, instance_ref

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


def parse_signal(file: Path, r: TableReader, instances: set[str]) -> Signal:
    """One ``[[signals]]`` table: inline times/values or a CSV file, held or linear."""
    r.only("to", "times", "values", "file", "column", "time_column", "interpolation", "rate_to")
    dst = instance_ref(file, r.key("to"), r.get("to", str), instances)
    interp = r.get("interpolation", str, "hold", check=lambda v: v in INTERPOLATIONS,
                   allowed=f"must be one of {', '.join(INTERPOLATIONS)}")
    rate_to = r.get("rate_to", str, "")
    if rate_to:
        if interp != "linear":
            raise ScenarioError(file, r.key("rate_to"), 'only applies to interpolation = "linear"')
        instance_ref(file, r.key("rate_to"), rate_to, instances)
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
            if not finite_number(x):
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
