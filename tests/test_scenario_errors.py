"""An invalid scenario fails with one message that names the file, the key and the problem, both from
``scenario.load`` and through ``frictionfmu run`` (exit code 2, no traceback)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bk_loop import loop_scenario
from conftest import fmu_file
from frictionfmu import cli
from frictionfmu.scenario import ScenarioError, load
from frictionfmu.simulation import simulate_array

VALID = loop_scenario('name = "errors"\nstop = 0.1\nstep = 1e-3', """
[[checks]]
kind = "final"
variable = "plant.x"
expected = 0.0
tol = 1.0

[sweep]
mode = "grid"
metrics = ["final(plant.x)"]
[sweep.parameters."ctrl.kp"]
values = [0.1, 0.2]
""")

# (what is wrong, text replaced, replacement, key named, words of the problem)
CASES = [
    ("misspelt key", "stop = 0.1", "stpo = 0.1", "scenario.stpo", ["unknown key", "did you mean 'stop'"]),
    ("wrong type", "step = 1e-3", 'step = "1 ms"', "scenario.step", ["must be a number", "str"]),
    ("out of range", "step = 1e-3", "step = 0.5", "scenario.step", ["out of range", "0 < step <= stop - start"]),
    ("misspelt key in [sweep]", 'mode = "grid"', 'mdoe = "grid"', "sweep.mdoe", ["unknown key", "'mode'"]),
    ("wrong type in [sweep]", "values = [0.1, 0.2]", 'values = [0.1, "x"]',
     'sweep.parameters."ctrl.kp".values[1]', ["finite number"]),
    ("out of range in [sweep]", 'mode = "grid"', 'mode = "monte_carlo"\nsamples = 0',
     "sweep.samples", ["out of range", "1 <= samples"]),
    ("unknown metric", 'metrics = ["final(plant.x)"]', 'metrics = ["last(plant.x)"]', "sweep.metrics[0]",
     ["unknown metric 'last'"]),
]


def _write(tmp_path: Path, old: str, new: str) -> Path:
    assert old in VALID
    f = tmp_path / "broken.toml"
    f.write_text(VALID.replace(old, new, 1))
    return f


def test_the_valid_scenario_loads(tmp_path: Path) -> None:
    f = tmp_path / "ok.toml"
    f.write_text(VALID)
    sc = load(f)
    assert sc.sweep_spec is not None and sc.sweep_spec.size() == 2


@pytest.mark.parametrize(("what", "old", "new", "key", "words"), CASES, ids=[c[0] for c in CASES])
def test_load_names_file_key_problem(tmp_path: Path, what: str, old: str, new: str, key: str,
                                     words: list[str]) -> None:
    f = _write(tmp_path, old, new)
    with pytest.raises(ScenarioError) as ei:
        load(f)
    e = ei.value
    assert e.file == str(f) and e.key == key, what
    msg = str(e)
    assert msg.startswith(f"{f}: {key}: ")
    for w in words:
        assert w in msg, (w, msg)


@pytest.mark.parametrize(("what", "old", "new", "key", "words"), CASES[:3], ids=[c[0] for c in CASES[:3]])
def test_cli_run_reports_it_without_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str], what: str,
                                              old: str, new: str, key: str, words: list[str]) -> None:
    f = _write(tmp_path, old, new)
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "results")])
    err = capsys.readouterr().err
    assert rc == cli.EXIT_INVALID != 0
    assert "Traceback" not in err
    assert f"{f}: {key}: " in err and all(w in err for w in words), err
    assert not (tmp_path / "results").exists()  # nothing half-written


def test_unknown_variable_found_by_the_master_names_the_key(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    from conftest import fmu_file

    fmu_file("FrictionMass", 2)
    f = _write(tmp_path, ", b = ", ", bb = ")  # the plant's damping, misspelt
    rc = cli.main(["run", str(f), "--out", str(tmp_path / "results")])
    err = capsys.readouterr().err
    assert rc == cli.EXIT_INVALID
    assert f"{f}: fmus.plant.parameters.bb: " in err and "no variable 'bb'" in err


def test_console_script_exit_code_and_stderr(tmp_path: Path) -> None:
    f = _write(tmp_path, *CASES[2][1:3])
    exe = Path(sys.executable).with_name("frictionfmu")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "frictionfmu.cli"]
    p = subprocess.run([*cmd, "run", str(f), "--out", str(tmp_path / "r")], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.strip() == f"error: {f}: scenario.step: value 0.5 is out of range: must satisfy " \
                               "0 < step <= stop - start = 0.1"


def test_a_relative_fmu_path_starts_at_the_scenario_files_folder(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    case = tmp_path / "study" / "cases"
    (tmp_path / "study" / "fmus").mkdir(parents=True)
    case.mkdir()
    mine = tmp_path / "study" / "fmus" / "MyPlant.fmu"
    shutil.copyfile(fmu_file("FrictionMass", 2), mine)
    (case / "ok.toml").write_text(VALID.replace('fmu = "FrictionMass"', 'fmu = "../fmus/MyPlant.fmu"'))
    (case / "ours.toml").write_text(VALID)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # neither the checkout nor the scenario's folder
    sc = load(Path("..") / "study" / "cases" / "ok.toml")
    assert sc.fmus["plant"].fmu == str(mine.resolve())
    got, want = simulate_array(sc, 2), simulate_array(load(case / "ours.toml"), 2)
    assert got.dtype == want.dtype and all(np.array_equal(got[k], want[k]) for k in want.dtype.names)
    (case / "missing.toml").write_text(VALID.replace('fmu = "FrictionMass"', 'fmu = "fmus/MyPlant.fmu"'))
    with pytest.raises(ScenarioError) as e:
        load(case / "missing.toml")
    assert e.value.key == "fmus.plant.fmu" and e.value.file == str(case / "missing.toml")
    assert str(case / "fmus" / "MyPlant.fmu") in e.value.problem and "does not exist" in e.value.problem
