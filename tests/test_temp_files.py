"""Nothing left behind: whoever extracts an FMU (or an SSP, or starts a local Dask cluster) owns the directory and
removes it (:mod:`frictionfmu.scratch`). A ``frictionfmu`` command, a serial sweep and a sweep on a local Dask
cluster leave their ``TMPDIR`` as empty as they found it; a freed :class:`~frictionfmu.fmu.Slave` removes the
extraction it made and never the one it was given."""

from __future__ import annotations

import gc
import multiprocessing
import os
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest
from bk_loop import loop_scenario, write_loop
from conftest import fmu_file
from frictionfmu import scratch
from frictionfmu.fmu import Slave
from frictionfmu.scenario import ScenarioError
from frictionfmu.ssp_import import load_ssp

LOOP = loop_scenario('name = "leak_loop"\nstop = 0.02\nstep = 1e-3', """
[record]
variables = ["plant.x", "ctrl.u"]
[sweep]
mode = "grid"
metrics = ["final(plant.x)"]
[sweep.parameters."ctrl.kp"]
values = [0.1, 0.5]
""")


def _cli(tmp_path: Path, *commands: list[str]) -> list[str]:
    """Run the ``frictionfmu`` commands one after the other in ONE fresh process (one import of the package)
    whose TMPDIR is an empty folder; what is left in that folder once the process has ended."""
    tmp = tmp_path / "tmpdir"
    tmp.mkdir(exist_ok=True)
    env = {**os.environ, "TMPDIR": str(tmp)}
    env.pop("FRICTIONFMU_FMU_STORE", None)
    script = ("import sys\nfrom frictionfmu.cli import main\n"
              f"print([main(c) for c in {[list(c) for c in commands]!r}])")
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == str([0] * len(commands)), r.stdout + r.stderr
    return sorted(os.listdir(tmp))


@pytest.fixture()
def loop_file(tmp_path: Path) -> Path:
    return write_loop(tmp_path / "loop.toml", LOOP)


def test_a_cli_run_and_an_ssp_round_trip_leave_tmpdir_empty(loop_file: Path, tmp_path: Path) -> None:
    assert _cli(tmp_path, ["run", str(loop_file), "--out", "out"], ["export-ssp", str(loop_file), "--out", "loop.ssp"],
                ["run", "loop.ssp", "--out", "ssp_out"]) == []  # the archive and its FMUs unpacked, removed
    assert (tmp_path / "out" / "leak_loop" / "results.csv").is_file()  # it ran (and extracted both FMUs)
    assert (tmp_path / "ssp_out" / "leak_loop" / "results.csv").is_file()


def test_a_serial_sweep_and_a_local_dask_sweep_leave_tmpdir_empty(loop_file: Path, tmp_path: Path) -> None:
    assert _cli(tmp_path, ["sweep", str(loop_file), "--workers", "0", "--no-progress", "--out", "serial"],
                ["sweep", str(loop_file), "--workers", "1", "--no-progress", "--out", "dask"]) == []
    for run in ("serial", "dask"):
        assert (tmp_path / run / "leak_loop" / "sweep.csv").read_text().count("\n") == 3  # header + 2 points


def test_what_a_killed_local_worker_made_goes_with_its_client(tmp_path: Path) -> None:
    """A worker ended without its exit handlers (os._exit, as a SIGKILL) cannot remove its directories: a local
    cluster's workers make them inside the client's own scratch directory, which the client removes."""
    tmp = tmp_path / "tmpdir"
    tmp.mkdir()
    script = """
import os
from distributed import Client
from frictionfmu import parallel, scratch
cluster = parallel.local_cluster(1)
with Client(cluster) as c:
    made = c.submit(lambda: str(scratch.make("fmu")), pure=False).result()
    assert os.path.isdir(made), made
    try:
        c.run(os._exit, 1)
    except Exception:
        pass
cluster.close()
print("made", made)
"""
    r = subprocess.run([sys.executable, "-c", script], env={**os.environ, "TMPDIR": str(tmp)}, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0 and "made " in r.stdout, r.stdout + r.stderr[-3000:]
    made = Path(r.stdout.split("made ", 1)[1].strip())
    assert made.name.startswith("frictionfmu-fmu-") and made.parent.name.startswith("frictionfmu-dask-")
    assert os.listdir(tmp) == []


@pytest.fixture()
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """This process's temporary directory pointed at an empty folder for the test."""
    d = tmp_path / "tmpdir"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


def test_a_freed_slave_removes_the_extraction_it_made(private_tmp: Path) -> None:
    s = Slave(fmu_file("FrictionMass", 2), "plant")
    made = Path(s.unzipdir)
    assert made.parent == private_tmp and made.name.startswith("frictionfmu-fmu-")
    assert (made / "modelDescription.xml").is_file()
    s.free()
    assert os.listdir(private_tmp) == []


def test_a_slave_never_freed_removes_its_extraction_when_collected(private_tmp: Path) -> None:
    s = Slave(fmu_file("SampledPController", 3), "ctrl")
    assert len(os.listdir(private_tmp)) == 1
    del s
    gc.collect()
    assert os.listdir(private_tmp) == []


def test_a_slave_given_an_unzipdir_never_deletes_it(private_tmp: Path, tmp_path: Path) -> None:
    given = tmp_path / "unpacked"
    with zipfile.ZipFile(fmu_file("FrictionMass", 3)) as z:
        z.extractall(given)
    for _ in range(2):  # a second slave on the same directory still finds it whole
        s = Slave(fmu_file("FrictionMass", 3), "plant", unzipdir=str(given))
        s.free()
    assert (given / "modelDescription.xml").is_file() and any((given / "binaries").rglob("*.so"))
    assert os.listdir(private_tmp) == []


def test_a_slave_that_cannot_load_its_binary_removes_its_extraction(private_tmp: Path, tmp_path: Path) -> None:
    broken = tmp_path / "NoBinary.fmu"
    with zipfile.ZipFile(fmu_file("FrictionMass", 2)) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    with pytest.raises(Exception):  # noqa: B017 (fmpy's own exception for a missing shared library)
        Slave(broken, "plant")
    assert os.listdir(private_tmp) == []


def test_an_ssp_entry_outside_the_archive_is_refused_and_nothing_is_left(private_tmp: Path, tmp_path: Path) -> None:
    evil = tmp_path / "evil.ssp"
    with zipfile.ZipFile(evil, "w") as z:
        z.writestr("SystemStructure.ssd", "<x/>")
        z.writestr("../escaped.txt", "x")
    with pytest.raises(ScenarioError, match=r"evil\.ssp.*\.\./escaped\.txt.*outside the archive's root"):
        load_ssp(evil)
    assert os.listdir(private_tmp) == [] and not (tmp_path / "escaped.txt").exists()


def _remove_all_in_child() -> None:
    scratch.remove_all()


def test_a_forked_child_never_removes_its_parents_directories(private_tmp: Path) -> None:
    d = scratch.make("fmu")
    try:
        child = multiprocessing.get_context("fork").Process(target=_remove_all_in_child)
        child.start()
        child.join(60)
        assert child.exitcode == 0 and d.is_dir()
    finally:
        scratch.remove(d)
    assert not d.exists() and os.listdir(private_tmp) == []

