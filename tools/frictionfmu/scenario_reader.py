"""Typed, checked access to the tables of a TOML scenario document: every error is a :class:`ScenarioError`
naming the file, the key and the problem (the reader of :mod:`frictionfmu.scenario` and its parts)."""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the file, the key and the problem."""

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file, self.key, self.problem = str(file), key, problem
        super().__init__(f"{file}: {key}: {problem}")


def _type_name(t: type | tuple[type, ...]) -> str:
    ts = t if isinstance(t, tuple) else (t,)
    return " or ".join({int: "integer", float: "number", str: "string", bool: "boolean", list: "array",
                        dict: "table"}[x] for x in ts)


class TableReader:
    """Typed access to one TOML table ``prefix`` of ``file``: :meth:`get` checks a key's type and range,
    :meth:`only` rejects the keys not named (with a close match as a hint)."""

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
            if not finite_number(v):  # TOML integers are unbounded in tomllib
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


def finite_number(x: Any) -> bool:
    """A finite int or float, not a bool, and for an int, one that converts to a float."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def instance_ref(file: Path, key: str, s: str, instances: set[str]) -> str:
    """``s`` if it reads ``"instance.variable"`` with a known instance, else the error for ``key``."""
    parts = s.split(".")
    if len(parts) != 2 or not all(p.isidentifier() for p in parts):
        raise ScenarioError(file, key, f"{s!r} must be 'instance.variable'")
    if parts[0] not in instances:
        raise ScenarioError(file, key, f"{s!r} names an unknown FMU instance {parts[0]!r}; "
                                       f"instances: {', '.join(sorted(instances))}")
    return s


def within_run(file: Path, key: str, t: float, start: float, stop: float) -> float:
    """A time a scenario names (a check's ``time``, ``t0``, ``t1``, a metric's ``at``): inside its run
    ``[start, stop]``, else a :class:`ScenarioError` (outside, a value would be read at the nearest end)."""
    if not start <= t <= stop:
        raise ScenarioError(file, key, f"time {t} is out of range: must satisfy start = {start} <= time <= "
                                       f"stop = {stop}")
    return t


def fail(file: Path, key: str, problem: str) -> str:
    """Raise the :class:`ScenarioError` (usable inside an expression)."""
    raise ScenarioError(file, key, problem)
