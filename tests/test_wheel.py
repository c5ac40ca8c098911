"""The wheel: it carries both FMI versions of every FMU and the scenario files, and installed into a fresh
venv it runs a paper's scenario from an empty directory with the checkout hidden (see ``installed.py``)."""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import pytest
from installed import HIDDEN, ROOT, Installed, hidden_checkout, installed, need_root


@pytest.fixture(scope="module")
def inst(testrun_id: str) -> Installed:
    need_root()
    got = installed(testrun_id)
    print(f"\nwheel {got.wheel.name}: {got.wheel.stat().st_size / 1e6:.2f} MB, built in {got.build_seconds:.0f} s")
    return got


def test_wheel_carries_both_fmi_versions_of_every_fmu_and_the_scenarios(inst: Installed) -> None:
    models = sorted(p.parent.name for p in (ROOT / "fmus").glob("*/model.toml"))
    scenarios = sorted(str(p.relative_to(ROOT / "scenarios")) for p in (ROOT / "scenarios").rglob("*.toml"))
    with zipfile.ZipFile(inst.wheel) as z:
        names = set(z.namelist())
        for m in models:
            for v in (2, 3):
                name = f"frictionfmu/fmus/fmi{v}/{m}.fmu"
                assert name in names, f"{name} missing from {inst.wheel.name}"
                with z.open(name) as f, zipfile.ZipFile(f) as fmu:
                    md = fmu.read("modelDescription.xml").decode()
                    assert re.search(rf'fmiVersion="{v}\.0"', md), f"{name}: not an FMI {v}.0 model description"
                    plat = "linux64" if v == 2 else "x86_64-linux"
                    assert f"binaries/{plat}/{m}.so" in fmu.namelist(), f"{name}: no {plat} binary"
        for s in scenarios:
            assert f"frictionfmu/scenarios/{s}" in names, f"scenario {s} missing from {inst.wheel.name}"
        assert "frictionfmu/native_loop.c" in names
        assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_installed_wheel_runs_bk_point_A_from_an_empty_directory_without_the_checkout(inst: Installed,
                                                                                      tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    probe = ("import frictionfmu.resources as r, frictionfmu; l = r.layout(); "
             f"print(l.kind, l.fmus, frictionfmu.__file__); import os; print(os.listdir({str(HIDDEN)!r}))")
    p = hidden_checkout(inst, [str(inst.python), "-c", probe], empty, timeout=120)
    assert p.returncode == 0, p.stderr
    kind, fmus, init = p.stdout.splitlines()[0].split()
    assert kind == "installed" and fmus.startswith(str(inst.venv)) and init.startswith(str(inst.venv)), p.stdout
    assert p.stdout.splitlines()[1] == "[]", "the checkout is not hidden"
    p = hidden_checkout(inst, [str(inst.python), "-m", "pip", "check"], empty, timeout=120)
    assert p.returncode == 0, f"the wheel's requirements are not met: {p.stdout}{p.stderr}"
    p = hidden_checkout(inst, [str(inst.bin("frictionfmu")), "run", "bk_point_A", "--out", "out"], empty, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    m = re.search(r"PASS: (\d+) of (\d+) checks pass", p.stdout)
    assert m and m.group(1) == m.group(2) and int(m.group(1)) > 0, p.stdout[-2000:]
    assert (empty / "out" / "bk_point_A" / "results.csv").is_file()
