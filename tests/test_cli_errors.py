"""What a user meets with bad input on the command line: one line naming the file (or the option), the key, the
value and the allowed range, exit code 2, no traceback, and no work done before the input is known to be good."""

from __future__ import annotations

import re
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest
from bk_loop import loop_scenario, write_loop
from conftest import fmu_file
from frictionfmu import cli

LOOP = loop_scenario('name = "cli_errors"\nstop = 0.02\nstep = 1e-3', """
[[checks]]
name = "samples"
kind = "final"
variable = "ctrl.samples"
expected = 21
tol = 0
[sweep]
mode = "grid"
metrics = ["final(plant.x)"]
[sweep.parameters."ctrl.kp"]
values = [0.1]
""")


def _scenario(tmp_path: Path, old: str = "", new: str = "") -> Path:
    assert old in LOOP
    return write_loop(tmp_path / "loop.toml", LOOP.replace(old, new, 1))


def _invalid(capsys: pytest.CaptureFixture[str], args: list[str], *words: str) -> str:
    """``frictionfmu ARGS`` exits with 2 and its last stderr line holds every one of ``words``."""
    rc = cli.main(args)
    err = capsys.readouterr().err
    assert rc == cli.EXIT_INVALID and "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("error: ") and all(w in last for w in words), last
    return last


@pytest.mark.parametrize("engine", ["fmpy", "native"])
def test_a_start_value_the_fmu_refuses_names_the_file_key_value_and_range(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], engine: str) -> None:
    f = _scenario(tmp_path, "tau = 0.002", "tau = 0.0")  # SampledPController: tau in (0, inf)
    _invalid(capsys, ["run", str(f), "--engine", engine, "--out", str(tmp_path / "r")],
             f"{f}: fmus.ctrl.parameters.tau: 0.0 is refused", "allowed (0, inf] [s]")


def test_start_values_refused_together_name_the_instance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _scenario(tmp_path, "fs = 0.0105", "fs = 0.001")  # FrictionMass: fs >= fc = 0.0105, checked at init
    _invalid(capsys, ["run", str(f), "--out", str(tmp_path / "r")],
             f"{f}: fmus.plant.parameters: the values together are refused", "fs = 0.001", "must be >= fc = 0.0105")


def test_a_check_on_an_unknown_variable_names_the_check_not_the_record(tmp_path: Path,
                                                                       capsys: pytest.CaptureFixture[str]) -> None:
    f = _scenario(tmp_path, 'variable = "ctrl.samples"', 'variable = "ctrl.sample"')
    _invalid(capsys, ["run", str(f), "--out", str(tmp_path / "r")],
             f"{f}: checks[0].variable: SampledPController (ctrl) has no variable 'sample'")


@pytest.mark.parametrize(("old", "new", "n"), [("step = 1e-3", "step = 1e-300", "2e+298"),
                                               ("stop = 0.02", "stop = 1e300", "1e+303")])
def test_a_run_of_more_steps_than_the_limit_is_refused_naming_the_step(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, n: str) -> None:
    f = _scenario(tmp_path, old, new)
    _invalid(capsys, ["run", str(f), "--out", str(tmp_path / "r")],
             f"{f}: scenario.step: ", f"gives {n} communication steps", "at most 1e+08")


@pytest.mark.parametrize("command", [["run", "SC"], ["sweep", "SC", "--workers", "0"], ["chart"], ["demo"],
                                     ["export-ssp", "SC"], ["export-fmu", "SC"]], ids=lambda c: c[0])
def test_an_out_path_through_a_file_is_refused_before_any_work(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                               command: list[str]) -> None:
    f = _scenario(tmp_path)
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder\n")
    out = str(blocker / "sub" / ("x.fmu" if command[0] == "export-fmu" else "x"))
    args = [str(f) if a == "SC" else a for a in command]
    _invalid(capsys, [*args, "--out", out], f"--out {out}: '{blocker}' is a file, not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.toml", "notes.txt"]  # nothing written anywhere


def test_export_fmu_onto_a_folder_and_report_of_a_missing_folder_are_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _scenario(tmp_path)
    _invalid(capsys, ["export-fmu", str(f), "--out", str(tmp_path)], f"--out {tmp_path}: is a folder")
    missing = tmp_path / "results"
    _invalid(capsys, ["report", "--out", str(missing)], f"--out {missing}: no such folder")
    assert not missing.exists()


def test_an_unknown_scenario_name_lists_the_names_there_are(capsys: pytest.CaptureFixture[str]) -> None:
    _invalid(capsys, ["run", "point_Z"], "point_Z: (file): no such file, and no scenario of that name",
             "point_A, point_B")


def test_validate_of_a_missing_file_is_invalid_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _invalid(capsys, ["validate", str(tmp_path / "Nothing.fmu")], f"FMU {tmp_path / 'Nothing.fmu'}: no such file")


def test_design_with_an_invalid_plant_is_invalid_input(capsys: pytest.CaptureFixture[str]) -> None:
    _invalid(capsys, ["design", "--d", "-0.1", "--T", "0.1", "0.2", "0.3"], "d = -0.1 m, allowed 0 < d < inf")
    _invalid(capsys, ["design", "--d", "0.1", "--m1", "nan", "--T", "0.1", "0.2", "0.3"], "m1 = nan")


@pytest.mark.parametrize(("option", "value", "words"), [("--workers", "-1", "-1 is out of range: must be >= 0"),
                                                        ("--workers", "two", "'two' is not an integer"),
                                                        ("--points-per-task", "0", "0 is out of range: must be >= 1")])
def test_sweep_counts_out_of_range_are_refused_by_the_parser(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                             option: str, value: str, words: str) -> None:
    with pytest.raises(SystemExit) as ei:  # argparse: usage and the error on stderr, exit code 2
        cli.main(["sweep", str(tmp_path / "loop.toml"), option, value])
    err = capsys.readouterr().err
    assert ei.value.code == cli.EXIT_INVALID and f"argument {option}: {words}" in err, err


def _fmu_copy(tmp_path: Path, name: str, edit: Callable[[str], str]) -> Path:
    """FrictionMass (FMI 2) under ``name`` with its modelDescription.xml passed through ``edit``."""
    out = tmp_path / name
    with zipfile.ZipFile(fmu_file("FrictionMass", 2)) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            dst.writestr(item, edit(data.decode()).encode() if item.filename == "modelDescription.xml" else data)
    return out


def _not_a_zip(tmp_path: Path) -> Path:
    out = tmp_path / "Fake.fmu"
    out.write_text("not a zip")
    return out


def _model_exchange_only(tmp_path: Path) -> Path:
    return _fmu_copy(tmp_path, "ME.fmu", lambda xml: re.sub(r"<CoSimulation.*?</CoSimulation>",
                                                            '<ModelExchange modelIdentifier="FrictionMass"/>', xml,
                                                            flags=re.S))


def _a_folder(tmp_path: Path) -> Path:
    out = tmp_path / "Folder.fmu"
    out.mkdir()
    return out


@pytest.mark.parametrize(("make", "words"), [
    (_a_folder, "is a folder, not an FMU file ('Folder.fmu' is relative to the scenario file's folder)"),
    (_not_a_zip, "cannot be read as an FMU (BadZipFile: File is not a zip file)"),
    (_model_exchange_only, "is not a co-simulation FMU")], ids=["a folder", "not a zip", "model exchange only"])
def test_a_file_that_is_no_co_simulation_fmu_names_the_fmu_key(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                               make: Callable[[Path], Path], words: str) -> None:
    fmu = make(tmp_path)
    f = write_loop(tmp_path / "loop.toml", loop_scenario('name = "not_fmu"\nstop = 0.02\nstep = 1e-3',
                                                         plant_fmu=fmu.name))
    _invalid(capsys, ["run", str(f), "--out", str(tmp_path / "r")], f"{f}: fmus.plant.fmu: {fmu}", words)


@pytest.mark.parametrize(("command", "old", "new", "key"), [
    ("run", 'kind = "final"\nvariable = "ctrl.samples"\nexpected = 21',
     'kind = "at_time"\nvariable = "ctrl.samples"\ntime = 0.5\nexpected = 21', "checks[0].time"),
    ("run", 'kind = "final"\nvariable = "ctrl.samples"\nexpected = 21\ntol = 0',
     'kind = "max"\nvariable = "ctrl.samples"\nt0 = -1.0\nbound = 21', "checks[0].t0"),
    ("sweep", 'metrics = ["final(plant.x)"]', 'metrics = ["at(plant.x, 0.5)"]', "sweep.metrics[0]")],
    ids=["check time", "check t0", "metric at"])
def test_a_time_outside_the_run_is_refused_not_read_at_its_end(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                               command: str, old: str, new: str, key: str) -> None:
    f = _scenario(tmp_path, old, new)  # the run is [0, 0.02] s: 0.5 s would read the last row, -1 s the first
    t = "-1.0" if "t0" in key else "0.5"
    _invalid(capsys, [command, str(f), "--out", str(tmp_path / "r")],
             f"{f}: {key}: time {t} is out of range: must satisfy start = 0.0 <= time <= stop = 0.02")
    assert not (tmp_path / "r").exists()
