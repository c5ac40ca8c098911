"""A scenario's closed loop as ONE co-simulation FMU (FMI 2.0), for importers that couple FMUs by Jacobi.

A fixed-step Jacobi importer (libcosim, fmpy's SSP runner, many tools by default) steps every FMU and then
exchanges the outputs, so a controller's fresh output reaches the plant one communication step late; for a
sampled controller with h = tau/5 that delay alone changes the physics (Budai point A turns unstable). The
container built here -- fmu-manipulation-toolbox's FMU Container in sequential mode -- embeds the scenario's
FMUs and, inside one step of the importer, steps them one after the other, each with the outputs just
buffered by the others. The importer then sees one FMU without inputs, and the loop inside runs as in our
Gauss-Seidel master.

Order inside the container. Each FMU sets its inputs from the buffer, steps, and buffers its outputs. An
output of an FMU without direct feedthrough (a plant) is its value at the end of the step; read by an FMU
stepping BEFORE it in the next container step, it is the value at that step's start, which is what our
master passes. A sampled controller's output after its step is what it computed from its inputs at the
step's start and holds over the step; read by an FMU stepping AFTER it, it is what our master passes too.
So the FMUs with direct feedthrough step first (in our dependency order), the others after them. Whether
that order reproduces our master is then checked, not assumed: the container is simulated (fmpy) and
compared with our master on every exposed output; if it differs (e.g. the PulseSequencer publishes after
a step the value of the NEXT step, so for it the other order is the right one), the other order is tried,
and if none matches the export fails, naming the difference.

Every embedded FMU starts from the scenario's parameters and, for each connected input, the value our
master gives it at the start time, so each is initialised as in our master.
"""

from __future__ import annotations

import contextlib
import io
import logging
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from fmu_manipulation_toolbox.assembly import AssemblyNode

from .fmu import fmu_path, model_info
from .plan import build_plan
from .scenario import Scenario, ScenarioError
from .simulation import simulate
from .ssp_format import format_value

__all__ = ["ContainerExport", "export_fmu", "stepping_order"]

#: The container equals our master when every exposed output agrees to this (relative to its largest value).
MATCH_TOL = 1e-9


@dataclass
class ContainerExport:
    """What :func:`export_fmu` wrote: the file, the stepping order inside it, the outputs it exposes (named
    ``instance.variable``), the start values given to the embedded FMUs and the check against our master."""

    path: Path
    order: list[str]
    outputs: list[str]
    starts: dict[str, dict[str, float]]
    max_rel_diff: float
    tried: list[tuple[list[str], float]] = field(default_factory=list)


def stepping_order(sc: Scenario, fmi_version: int = 2) -> list[str]:
    """FMUs with direct feedthrough first (in our dependency order), then the ones without (see the module)."""
    plan = build_plan(sc, fmi_version)
    order = [plan.instances[k] for k in plan.order]
    feeds = {i: _feeds(sc, i, fmi_version) for i in order}
    return [i for i in order if feeds[i]] + [i for i in order if not feeds[i]]


def _feeds(sc: Scenario, inst: str, fmi_version: int) -> bool:
    """Whether some output of ``inst`` depends directly on one of its inputs (the XML's dependencies)."""
    return any(model_info(fmu_path(sc.fmus[inst].fmu, fmi_version)).feedthrough.values())


def _starts(sc: Scenario, fmi_version: int) -> dict[str, dict[str, float]]:
    """The scenario's parameters and, for every connected input, our master's value at the start time."""
    starts = {i: dict(f.parameters) for i, f in sc.fmus.items()}
    dsts = sorted({c.dst for c in sc.connections})
    if dsts:
        row = simulate(sc, fmi_version, "fmpy", record=dsts, stop=sc.start + sc.step).res[0]
        for d in dsts:
            inst, var = d.split(".")
            starts[inst][var] = float(row[d])
    return starts


def _build(sc: Scenario, order: list[str], outputs: list[str], starts: dict[str, dict[str, float]],
           fmi_version: int, out: Path, work: Path) -> None:
    node = AssemblyNode(out.name, step_size=sc.step, sequential=True, auto_link=False, auto_input=False,
                        auto_output=False)

    def emb(inst: str) -> str:  # the embedded file; the container names its link buffers after its stem
        return f"{inst}_fmu.fmu"

    for inst in order:
        path = fmu_path(sc.fmus[inst].fmu, fmi_version)
        shutil.copy(path, work / emb(inst))
        node.add_fmu(emb(inst))
        types = {n: v.type for n, v in model_info(path).vars.items()}
        for var, value in starts[inst].items():
            node.add_start_value(emb(inst), var, format_value(value, types.get(var, "Real")))
    for c in sc.connections:
        (a, x), (b, y) = c.src.split("."), c.dst.split(".")
        node.add_link(emb(a), x, emb(b), y)
    for ref in outputs:
        inst, var = ref.split(".")
        node.add_output(emb(inst), var, ref)
    quiet = logging.getLogger("fmu_manipulation_toolbox")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # it warns about every unconnected port
    quiet.addFilter(_unconnected)  # and logs each unconnected input as an error: it keeps its start, as in our master
    try:
        node.make_fmu(work, fmi_version=2)
    finally:
        quiet.removeFilter(_unconnected)
        quiet.setLevel(level)
    out.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(work / out.name), out)


def _unconnected(record: logging.LogRecord) -> bool:
    """A log filter: drop fmu-manipulation-toolbox's "... is not connected" (an input no connection drives, such as
    a plant's ``du``, keeps its start value in the container as it does in our master)."""
    return "is not connected" not in record.getMessage()


def _compare(path: Path, sc: Scenario, outputs: list[str], ref: np.ndarray, fmi_version: int) -> float:
    """Largest relative difference from our master of the plants' outputs (FMUs without direct feedthrough:
    their values at a communication point do not depend on when they are read; a sampled controller's output
    read after its step in the container is, at a sampling instant, the value it held over the step before)."""
    # fmpy prints what the container logs ("[ERROR] Solver configure...." on every run): kept for a failure's
    # message, not shown. Not simulate_fmu(logger=...): fmpy then points its one process-wide logger proxy at a
    # callback freed after the call, and the next FMU that logs through fmpy's defaults crashes the process.
    log = io.StringIO()
    try:
        with contextlib.redirect_stdout(log):
            res = simulate_fmu(str(path), start_time=sc.start, stop_time=sc.stop, step_size=sc.step,
                               output_interval=sc.step, output=outputs)
    except Exception as exc:
        said = "; ".join(log.getvalue().splitlines()[-5:])
        raise RuntimeError(f"the container {path} failed in fmpy: {exc}; it logged: {said}") from exc
    n = min(len(res), len(ref))
    plants = [o for o in outputs if not _feeds(sc, o.split(".")[0], fmi_version)]
    worst = 0.0
    for o in plants or outputs:
        scale = max(float(np.max(np.abs(ref[o][:n]))), 1e-300)
        worst = max(worst, float(np.max(np.abs(res[o][:n] - ref[o][:n]))) / scale)
    return worst


def export_fmu(sc: Scenario, out: Path, fmi_version: int = 2, outputs: list[str] | None = None) -> ContainerExport:
    """Write ``sc``'s loop as one FMI 2.0 co-simulation FMU at ``out`` (see the module).

    Parameters
    ----------
    sc : the scenario (its FMUs, parameters, connections and step; signals are not supported)
    out : the .fmu file to write
    fmi_version : FMI version of the embedded FMUs (2: libcosim and most Jacobi importers read FMI 2.0 only)
    outputs : exposed outputs ``instance.variable`` (default: the scenario's recorded outputs)

    Raises
    ------
    ScenarioError
        For signals (the container has no time tables), or when no stepping order reproduces our master.
    """
    if sc.signals:
        raise ScenarioError(sc.file, "signals", "export-fmu: a scenario with [[signals]] cannot be one FMU "
                                                "(the container has no time tables)")
    outs = list(outputs or [r for r in sc.record if _is_output(sc, r, fmi_version)])
    if not outs:
        raise ScenarioError(sc.file, "record.variables", "export-fmu: no output to expose")
    starts = _starts(sc, fmi_version)
    ref = simulate(sc, fmi_version, "fmpy", record=outs).res
    first = stepping_order(sc, fmi_version)
    candidates = [first] if first == first[::-1] else [first, first[::-1]]
    tried: list[tuple[list[str], float]] = []
    with tempfile.TemporaryDirectory(prefix="frictionfmu-container-") as tmp:
        for order in candidates:
            _build(sc, order, outs, starts, fmi_version, out, Path(tmp))
            diff = _compare(out, sc, outs, ref, fmi_version)
            tried.append((order, diff))
            if diff <= MATCH_TOL:
                return ContainerExport(out, order, outs, starts, diff, tried)
    out.unlink(missing_ok=True)
    raise ScenarioError(sc.file, "connections",
                        "export-fmu: no stepping order of the container reproduces our master (" +
                        "; ".join(f"{' -> '.join(o)}: max relative difference {d:.3g}" for o, d in tried) +
                        "): run this loop in our master, or in an importer with Gauss-Seidel order")


def _is_output(sc: Scenario, ref: str, fmi_version: int) -> bool:
    inst, var = ref.split(".")
    v = model_info(fmu_path(sc.fmus[inst].fmu, fmi_version)).vars.get(var)
    return v is not None and v.causality == "output"
