"""The ``[analysis]`` options of a study, declared once and checked before the study runs.

A study declares its keys as ``{key: Opt(...)}`` (type, default, range); :class:`Options` refuses an unknown
key, a wrong type or a value out of range with a :class:`~frictionfmu.scenario_reader.ScenarioError` that
names the scenario file, ``analysis.<key>``, the value and the allowed range, and then hands out the values
(the defaults where a key is absent). Every study of every paper reads its options through this module.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any

from ..scenario import Scenario
from ..scenario_reader import finite_number

REQUIRED: Any = ...  # an option without a default must be given

_TYPE_NAMES = {float: "a number", int: "an integer", str: "a string", bool: "a boolean", list: "an array"}
_ITEM_NAMES = {float: "numbers", int: "integers", str: "strings"}


@dataclass(frozen=True)
class Opt:
    """One option: its type, default and range.

    typ : float, int, str, bool or list (an array of ``item``)
    default : the value when the key is absent (:data:`REQUIRED`: it must be given)
    lo, hi : bounds of a number (of every item of an array); ``lo_open`` / ``hi_open`` exclude them
    choices : the allowed values (strings)
    item : the type of an array's items (float or int or str)
    min_len : the fewest items of an array
    """

    typ: type
    default: Any = REQUIRED
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] = ()
    item: type | None = None
    min_len: int = 0

    def number_range(self) -> str:
        """The range of a number, as the error messages state it (``""``: any finite value)."""
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return " and ".join(parts)

    def allowed(self) -> str:
        """What the option accepts, e.g. ``an integer >= 2`` or ``an array of numbers > 0``."""
        if self.choices:
            return f"one of {', '.join(repr(c) for c in self.choices)}"
        rng = self.number_range()
        if self.typ is list:
            what = f"an array of {_ITEM_NAMES[self.item or float]}" + (f" {rng}" if rng else "")
            return what + (f", at least {self.min_len} of them" if self.min_len else "")
        return _TYPE_NAMES[self.typ] + (f" {rng}" if rng else "")


def positive(typ: type = float, default: Any = REQUIRED) -> Opt:
    """A number > 0 (finite)."""
    return Opt(typ, default, lo=0.0, lo_open=True)


def at_least(n: int, default: Any = REQUIRED) -> Opt:
    """An integer >= ``n``."""
    return Opt(int, default, lo=n)


Spec = dict[str, Opt]


class Options:
    """The checked ``[analysis]`` options of ``sc`` for a study that declares ``spec`` (``kind`` aside)."""

    def __init__(self, sc: Scenario, spec: Spec) -> None:
        self.sc, self.spec = sc, spec
        unknown = sorted(set(sc.analysis) - {"kind", *spec})
        if unknown:
            u = unknown[0]
            close = difflib.get_close_matches(u, list(spec), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self._error(u, f"unknown option {u!r}{hint}; the study {sc.analysis.get('kind')!r} allows: "
                                 f"{', '.join(spec) or 'no options'}")
        self.values = {k: self._read(k, o) for k, o in spec.items()}

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def _error(self, key: str, problem: str) -> Exception:
        return self.sc.error(f"analysis.{key}", problem)

    def _read(self, key: str, o: Opt) -> Any:
        if key not in self.sc.analysis:
            if o.default is REQUIRED:
                raise self._error(key, f"is required: {o.allowed()}")
            return o.default
        v = self.sc.analysis[key]
        if o.typ is not list:
            return self._scalar(key, v, o, o.typ)
        if not isinstance(v, list):
            raise self._error(key, f"must be {o.allowed()}, got {type(v).__name__} {v!r}")
        if len(v) < o.min_len:
            raise self._error(key, f"value {v!r} is out of range: must be {o.allowed()}")
        return [self._scalar(f"{key}[{i}]", x, o, o.item or float) for i, x in enumerate(v)]

    def _scalar(self, key: str, v: Any, o: Opt, typ: type) -> Any:
        """``v`` of type ``typ`` within ``o``'s range (an integer where a number is asked for becomes a float)."""
        if typ is float and finite_number(v) and isinstance(v, int):
            v = float(v)
        if not isinstance(v, typ) or (isinstance(v, bool) and typ is not bool):
            raise self._error(key, f"must be {o.allowed()}, got {type(v).__name__} {v!r}")
        if isinstance(v, float) and not math.isfinite(v):
            raise self._error(key, f"value {v!r} is out of range: must be finite, {o.allowed()}")
        if o.choices and v not in o.choices:
            raise self._error(key, f"value {v!r} is out of range: must be {o.allowed()}")
        if typ in (int, float) and not _within(v, o):
            raise self._error(key, f"value {v!r} is out of range: must be {o.number_range()}")
        return v

    def increasing(self, lo_key: str, hi_key: str) -> None:
        """Refuse ``hi_key <= lo_key`` (an axis from ``lo_key`` to ``hi_key``), naming ``hi_key``."""
        lo, hi = self[lo_key], self[hi_key]
        if not hi > lo:
            raise self._error(hi_key, f"value {hi!r} is out of range: must be > {lo:g} (analysis.{lo_key})")


def _within(v: float, o: Opt) -> bool:
    if o.lo is not None and (v <= o.lo if o.lo_open else v < o.lo):
        return False
    return not (o.hi is not None and (v >= o.hi if o.hi_open else v > o.hi))
