"""Raw FMI calls on our FMUs through fmpy's slaves, with the log captured (for conformance tests)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from frictionfmu import scratch
from frictionfmu.fmu import Slave


def slave(path: Path, name: str = "inst") -> Slave:
    """Our wrapper (captures log messages in ``.log``)."""
    return Slave(path, instance_name=name)


def raw_slave(path: Path) -> tuple[Any, Any]:
    """(model description, un-instantiated fmpy slave); its extraction is removed when the test process exits."""
    md = read_model_description(str(path))
    d = str(scratch.unzip(path, "fmu"))
    cls = FMU2Slave if md.fmiVersion.startswith("2") else FMU3Slave
    return md, cls(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                   instanceName="raw")


def default_run(s: Slave, n: int, h: float, start: float = 0.0) -> list[list[float]]:
    """Initialise with defaults and step n times, returning every Real output after each step."""
    s.setup(start, None, {})
    s.exit_init()
    outs = [v for v in s.vars.values() if v.causality == "output" and v.type == "Real"]
    rows = []
    t = start
    for i in range(n):
        s.do_step(t, h)
        t = start + (i + 1) * h
        rows.append(s.get_many(outs))
    return rows
