"""Input tables for scripted fmpy runs: piecewise-linear signals with their rate, as ``fmpy.simulate_fmu``
takes them.

Our plants take an affine input over each communication step, ``u + du (t - t_k)``, and integrate it in
closed form. fmpy interpolates every input column linearly between rows and, at a time listed twice, cuts
the step there and applies the second row (its "input event"). :func:`piecewise_linear` therefore writes
each interior breakpoint twice, with the slope of the segment before and after it in the ``du`` column, so
that fmpy sets ``u(t_k)`` and the slope of the current segment at every step and never steps across a
breakpoint: the run is exact on any output grid. ``fmpy.simulate_fmu(..., set_input_derivatives=True)`` is
not the route: fmpy 0.3.32 raises ``ValueError`` in ``Input.apply`` with it, and FMI 3 has no input
derivative call at all; the ``du`` input works in both versions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["piecewise_linear"]


def piecewise_linear(t: Sequence[float] | np.ndarray, u: Sequence[float] | np.ndarray, *, name: str = "u",
                     rate: str = "du") -> np.ndarray:
    """The structured array for ``fmpy.simulate_fmu(input=...)`` of the signal through the points (t, u).

    Parameters
    ----------
    t : breakpoint times [s], strictly increasing, finite (at least one); ``t[0]`` should be the start
        time of the run (fmpy holds the first row before it)
    u : values at the breakpoints (the input's unit, e.g. N), finite; straight segments between them, the
        first value before ``t[0]`` and the last after ``t[-1]`` (rate 0 there)
    name, rate : the input and its rate input (``du`` [unit/s] on our plants)

    Returns
    -------
    numpy structured array with fields ``time``, ``name`` and ``rate`` (float64): one row per end point,
    two per interior breakpoint (slope before, slope after; fmpy cuts the step there), and a last row with
    rate 0 that ends the ramp.
    """
    tt = np.asarray(t, dtype=np.float64).ravel()
    uu = np.asarray(u, dtype=np.float64).ravel()
    if tt.size == 0 or tt.size != uu.size:
        raise ValueError(f"t and u must be non-empty and of equal length, got {tt.size} and {uu.size}")
    for label, arr in (("t", tt), ("u", uu)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{label}[{bad[0]}] = {arr[bad[0]]!r} is not finite")
    steps = np.diff(tt)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ValueError(f"t must be strictly increasing: t[{k}] = {tt[k]!r} <= t[{k - 1}] = {tt[k - 1]!r}")
    if name == rate or not name or not rate or name == "time" or rate == "time":
        raise ValueError(f"name = {name!r} and rate = {rate!r} must be distinct non-empty column names other "
                         "than 'time'")
    slopes = np.diff(uu) / steps if tt.size > 1 else np.zeros(0)
    rows: list[tuple[float, float, float]] = []
    for k in range(tt.size):
        before = slopes[k - 1] if k > 0 else (slopes[0] if slopes.size else 0.0)
        after = slopes[k] if k < slopes.size else 0.0
        rows.append((float(tt[k]), float(uu[k]), float(before)))
        if before != after:
            rows.append((float(tt[k]), float(uu[k]), float(after)))
    return np.array(rows, dtype=[("time", "f8"), (name, "f8"), (rate, "f8")])
