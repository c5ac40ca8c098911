"""The ``[sweep]`` table of a scenario (schema in :mod:`frictionfmu.scenario`): swept start values (grid axes or
Monte Carlo distributions) and the metrics recorded per run, validated into a :class:`SweepSpec`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .scenario_reader import ScenarioError, TableReader, finite_number, instance_ref

SWEEP_MODES = ("grid", "monte_carlo")
METRIC_KINDS = ("final", "initial", "min", "max", "max_abs", "mean", "rms", "at", "checks_failed")
DISTRIBUTIONS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std")}
MAX_SWEEP_POINTS = 10_000_000  # rows stream to disk (frictionfmu.sinks): the bound only catches typos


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


def parse_metric(file: Path, key: str, text: Any, instances: set[str]) -> Metric:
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
        return Metric(text, kind, instance_ref(file, key, args[0], instances), t)
    if len(args) != 1:
        raise ScenarioError(file, key, f"{text!r}: {kind!r} takes one variable, {kind}(plant.x)")
    return Metric(text, kind, instance_ref(file, key, args[0], instances))


def parse_sweep_parameter(file: Path, key: str, table: Any, ref: str, mode: str) -> SweepParameter:
    r = TableReader(file, table, key)
    if mode == "grid":
        if "values" in r.table:
            r.only("values")
            vals = r.get("values", list, check=lambda v: len(v) > 0, allowed="must not be empty")
            for j, x in enumerate(vals):
                if not finite_number(x):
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


def parse_sweep(file: Path, table: dict[str, Any], instances: set[str]) -> SweepSpec:
    """Validate the ``[sweep]`` table (schema in the module docstring)."""
    r = TableReader(file, table, "sweep")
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
    pr = TableReader(file, r.get("parameters", dict), "sweep.parameters")
    if not pr.table:
        raise ScenarioError(file, "sweep.parameters", "needs at least one swept parameter")
    params = tuple(parse_sweep_parameter(file, f'sweep.parameters."{ref}"', t,
                                          instance_ref(file, f'sweep.parameters."{ref}"', ref, instances), mode)
                   for ref, t in pr.table.items())
    metrics_raw = r.get("metrics", list, check=lambda v: len(v) > 0, allowed="must name at least one metric")
    metrics = tuple(parse_metric(file, f"sweep.metrics[{i}]", m, instances)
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
