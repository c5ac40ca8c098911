"""Shared fixtures: the built FMUs (``make fmus`` builds them before the tests run)."""

from __future__ import annotations

import os
import shutil
import uuid
from pathlib import Path
from typing import NoReturn

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / os.environ.get("FRICTIONFMU_BUILD", "build")  # make sanitize: build-asan
MODELS = sorted(p.parent.name for p in (ROOT / "fmus").glob("*/model.toml"))
VERSIONS = (2, 3)


def fmu_file(name: str, version: int) -> Path:
    p = BUILD / "fmus" / f"fmi{version}" / f"{name}.fmu"
    if not p.exists():
        pytest.fail(f"{p} is missing: run 'make fmus' (make test does it first)")
    return p


ALL_FMUS = [(n, v) for n in MODELS for v in VERSIONS]


@pytest.fixture(params=ALL_FMUS, ids=[f"{n}-fmi{v}" for n, v in ALL_FMUS])
def any_fmu(request: pytest.FixtureRequest) -> tuple[str, int, Path]:
    name, version = request.param
    return name, version, fmu_file(name, version)


def fmi_sim() -> str:
    """The fmi-sim binary: on PATH or in ~/.cargo/bin, where `cargo install fmi-sim` puts it (.ci/run installs it
    with the same rule). A missing binary fails the test, it never skips it."""
    exe = shutil.which("fmi-sim") or str(Path.home() / ".cargo" / "bin" / "fmi-sim")
    if not Path(exe).is_file():
        pytest.fail("fmi-sim is not installed: `apt-get install -y libclang-dev && cargo install fmi-sim "
                    "--version 0.7.0` (.ci/run does it)")
    return exe


def missing_tool(reason: str) -> NoReturn:
    """A tool a test needs is absent: under CI (CI=true, set by .ci/run, which installs every tool) the test
    fails, so an install step that stops working is seen; on a developer's machine it skips with the reason."""
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"{reason} (CI=true: .ci/run should have installed it)")
    pytest.skip(reason)


# --- one id per test run, shared by the xdist workers, and what the run leaves in /tmp under it -------------
def pytest_configure(config: pytest.Config) -> None:
    """The controller chooses the run's id before xdist starts its workers (they receive it as ``testrunuid``)."""
    if not hasattr(config, "workerinput"):
        config.option.testrunuid = getattr(config.option, "testrunuid", None) or uuid.uuid4().hex


def run_id(config: pytest.Config) -> str:
    """This test run's id: the same in the controller and in every xdist worker (also with ``-n 0``)."""
    if hasattr(config, "workerinput"):
        return str(config.workerinput["testrunuid"])
    return str(config.option.testrunuid)


def wheel_dir(uid: str) -> Path:
    """Where this run's wheel and its venv live (tests/installed.py): outside the checkout, removed at the end of
    the run (:func:`pytest_sessionfinish`)."""
    return Path("/tmp") / f"frictionfmu-wheel-{uid}"


@pytest.fixture(scope="session")
def testrun_id(request: pytest.FixtureRequest) -> str:
    return run_id(request.config)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """The controller (after every worker has finished) removes what this run put under :func:`wheel_dir`."""
    if not hasattr(session.config, "workerinput"):
        shutil.rmtree(wheel_dir(run_id(session.config)), ignore_errors=True)
