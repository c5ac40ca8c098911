"""What the Budai & Kovacs (2017) studies share: the verdicts and envelope shapes a scenario may expect, the
tolerances of the co-simulation against the exact reference, typed ``[analysis]`` options and the engine."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..scenario import Scenario
from ..simulation import resolve_engine
from . import AnalysisContext

VERDICTS = ("stable", "unstable")
SHAPES = ("exponential", "linear", "concave", "convex")

# tolerances of the co-simulation against the exact reference (both exact; they differ by round-off only)
PEAK_RTOL = 1e-9  # peaks, relative to the largest amplitude of the run
RESIDUAL_TOL = 1e-12  # closed-form continuation vs the next co-simulated state (relative)
EVENT_T_TOL = 1e-12  # s: event times, plant's own vs reconstructed


class Options:
    """Typed access to a study's ``[analysis]`` options, errors naming ``analysis.<key>``."""

    def __init__(self, sc: Scenario, allowed: tuple[str, ...]) -> None:
        self.sc, self.t = sc, sc.analysis
        unknown = sorted(set(self.t) - {"kind", *allowed})
        if unknown:
            raise sc.error(f"analysis.{unknown[0]}", f"unknown option; allowed: {', '.join(allowed)}")

    def get(self, key: str, typ: type, default: Any = ..., allowed: tuple[Any, ...] = (),
            positive: bool = False) -> Any:
        if key not in self.t:
            if default is ...:
                raise self.sc.error(f"analysis.{key}", "is required")
            return default
        v = self.t[key]
        if typ is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, typ) or (isinstance(v, bool) and typ is not bool):
            raise self.sc.error(f"analysis.{key}", f"must be a {typ.__name__}, got {v!r}")
        if allowed and v not in allowed:
            raise self.sc.error(f"analysis.{key}", f"value {v!r} is out of range: must be one of {allowed}")
        if positive and not (v > 0 and math.isfinite(v)):
            raise self.sc.error(f"analysis.{key}", f"value {v!r} is out of range: must be finite and > 0")
        return v


def fmt(a: np.ndarray, n: int = 8, digits: int = 5) -> str:
    """A short rendering of a sequence: the first ``n`` and the last 3 entries."""
    f = f"{{:.{digits}f}}"
    head = " ".join(f.format(v) for v in a[:n])
    return head + (f" ... {' '.join(f.format(v) for v in a[-3:])}" if a.size > n + 3 else
                   (" " + " ".join(f.format(v) for v in a[n:]) if a.size > n else ""))


def study_engine(ctx: AnalysisContext) -> tuple[str, list[str]]:
    """The engine a study runs on and the fallback message (as a note), if there was one."""
    eng, msg = resolve_engine(ctx.engine)
    return eng, [msg] if msg else []
