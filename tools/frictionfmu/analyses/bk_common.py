"""What the Budai & Kovacs (2017) studies share: the verdicts and envelope shapes a scenario may expect, the
tolerances of the co-simulation against the exact reference and the engine (each study declares its
``[analysis]`` options, :mod:`frictionfmu.analyses.options`)."""

from __future__ import annotations

import numpy as np

from ..simulation import resolve_engine
from . import AnalysisContext

VERDICTS = ("stable", "unstable")
SHAPES = ("exponential", "linear", "concave", "convex")

# tolerances of the co-simulation against the exact reference (both exact; they differ by round-off only)
PEAK_RTOL = 1e-9  # peaks, relative to the largest amplitude of the run
RESIDUAL_TOL = 1e-12  # closed-form continuation vs the next co-simulated state (relative)
EVENT_T_TOL = 1e-12  # s: event times, plant's own vs reconstructed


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
