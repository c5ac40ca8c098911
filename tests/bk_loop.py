"""The Budai & Kovacs (2017) loop as test data: the Table 1 disk with Coulomb friction (``plant``, FrictionMass)
under the sampled P law of Table 2 point A (``ctrl``, SampledPController), each feeding the other.

The two FMU tables and the two connections are those of ``scenarios/budai_kovacs_2017/point_A.toml`` (its
Coulomb loop ``plant``/``ctrl``), read from that file, so that the paper's values stand in one place; a test
gives its own ``[scenario]`` keys and whatever else it needs (``[record]``, ``[[checks]]``, ``[sweep]``).
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path
from typing import Any

from conftest import fmu_file

POINT_A = Path(__file__).resolve().parents[1] / "scenarios" / "budai_kovacs_2017" / "point_A.toml"
LOOP = ("plant", "ctrl")


@functools.cache
def _point_a() -> dict[str, Any]:
    return tomllib.loads(POINT_A.read_text())


def _inline(table: dict[str, Any]) -> str:
    return "{ " + ", ".join(f"{k} = {v!r}" for k, v in table.items()) + " }"


def loop_scenario(scenario: str, rest: str = "", plant_fmu: str = "") -> str:
    """A scenario document: ``[scenario]`` with the lines ``scenario``, the point A loop, then ``rest``.

    ``plant_fmu``: another FMU for the plant (e.g. a path to a copy of FrictionMass), same parameters.
    """
    doc = _point_a()
    fmus = {inst: dict(doc["fmus"][inst]) for inst in LOOP}
    if plant_fmu:
        fmus["plant"]["fmu"] = plant_fmu
    parts = ["[scenario]", scenario.strip()]
    for inst, t in fmus.items():
        parts += [f"[fmus.{inst}]", f'fmu = "{t["fmu"]}"', f"parameters = {_inline(t['parameters'])}"]
    for c in doc["connections"]:
        if {c["from"].split(".")[0], c["to"].split(".")[0]} <= set(LOOP):
            parts += ["[[connections]]", f'from = "{c["from"]}"', f'to = "{c["to"]}"']
    return "\n".join(parts) + "\n" + rest.lstrip("\n")


def write_loop(path: Path, text: str) -> Path:
    """Write the scenario ``text`` to ``path`` once the loop's two FMUs are built (FMI 2; a missing one fails the
    test with conftest's message)."""
    for inst in LOOP:
        fmu_file(_point_a()["fmus"][inst]["fmu"], 2)
    path.write_text(text)
    return path
