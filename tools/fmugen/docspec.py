"""The ``[documentation_plot]`` table of a ``model.toml``: what an FMU's documentation plot shows.

The plot is the model's default experiment (``[default_experiment]``, no input set) and, when the table has
an ``input``, a second run of the same experiment with that input, a piecewise-linear signal through the
points (``t``, ``values``) [s, the input's unit]. An input with a rate input (``rate_of``) is driven with it
so that the FMU sees the signal exactly between communication points (``frictionfmu.inputs.piecewise_linear``);
one without is set to the signal's value at every communication point (fmpy interpolates between the
points), which is all a sampled input is read at. That is how an FMU without an input in its default
experiment still documents what happens under one (FrictionMass: the breakaway; SampledPController: the
zero-order hold of a ramp). ``outputs`` names the outputs drawn (default: the first six Real outputs);
``caption`` is the text under the plot in ``documentation/index.html``.

Standard library only (fmugen runs before any virtual environment exists).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from typing import Any


@dataclass(frozen=True)
class PlotInput:
    name: str  # the input variable
    rate: str  # its rate input (rate_of = name); "" if it has none (set at the communication points)
    t: tuple[float, ...]  # [s], strictly increasing
    values: tuple[float, ...]  # the input's unit


@dataclass(frozen=True)
class PlotSpec:
    outputs: tuple[str, ...]  # empty: the first six Real outputs
    caption: str
    input: PlotInput | None


def load_plot(where: str, data: dict[str, Any], causality: dict[str, str], rate_of: dict[str, str],
              start: float, stop: float) -> PlotSpec:
    """The table's spec; ``causality``: variable -> causality, ``rate_of``: input -> its rate input.

    Raises ValueError naming the file, the key and the value for anything the plot could not draw.
    """
    table = data.get("documentation_plot", {})
    unknown = set(table) - {"outputs", "caption", "input"}
    if unknown:
        raise ValueError(f"{where}: documentation_plot has unknown keys {sorted(unknown)}")
    outputs = tuple(table.get("outputs", ()))
    for o in outputs:
        if causality.get(o) != "output":
            raise ValueError(f"{where}: documentation_plot.outputs entry {o!r} is not an output")
    inp = None
    if "input" in table:
        spec = table["input"]
        key = f"{where}: documentation_plot.input"
        name = spec.get("name", "")
        if causality.get(name) != "input":
            raise ValueError(f"{key}.name = {name!r}: must be an input")
        t = tuple(float(x) for x in spec.get("t", ()))
        values = tuple(float(x) for x in spec.get("values", ()))
        if not t or len(t) != len(values) or not all(math.isfinite(x) for x in t + values):
            raise ValueError(f"{key}: t and values must be non-empty, finite and of equal length")
        if any(b <= a for a, b in pairwise(t)) or not start <= t[0] < stop:
            raise ValueError(f"{key}.t = {list(t)}: must increase strictly from within [{start}, {stop})")
        inp = PlotInput(name, rate_of.get(name, ""), t, values)
    return PlotSpec(outputs, str(table.get("caption", "")), inp)
