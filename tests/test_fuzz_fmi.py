"""Hostile use (issue 8): fuzz every FMU in both FMI versions with tests/fuzz_fmi.py, one subprocess each.

Budget: ``FUZZ_SECONDS`` (default 60) of wall time in total, split over the campaigns and the xdist workers.
Seed: ``FUZZ_SEED`` (default 20261213). A crash (signal or sanitizer report) is replayed with ``--trace`` to
report the call sequence; a hang is reported by the fuzzer's watchdog; an invariant violation by the fuzzer.
The counts go to ``<build>/fuzz-report/<FMU>-fmi<v>.json`` (``python tests/fuzz_fmi.py --summary DIR``).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest
from robustness import BUILD, TARGET_IDS, TARGETS, fmu_file, python, python_child_env, sanitizer_report

FUZZER = Path(__file__).with_name("fuzz_fmi.py")
SEED = int(os.environ.get("FUZZ_SEED", "20261213"))
TOTAL_SECONDS = float(os.environ.get("FUZZ_SECONDS", "60"))
HANG_SECONDS = float(os.environ.get("FUZZ_HANG_SECONDS", "30"))
REPORT = BUILD / "fuzz-report"
HARNESS_TARGET = ("Integrator", 2)  # the trivial benchmark FMU: tests of the harness itself


def campaign_seconds() -> float:
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    return max(1.0, TOTAL_SECONDS * workers / len(TARGETS))


def run_fuzzer(fmu: Path, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run([python(), str(FUZZER), str(fmu), *args], capture_output=True, text=True,
                          timeout=timeout, env=python_child_env())


def explain_failure(fmu: Path, seed: int, res: subprocess.CompletedProcess[str]) -> str:
    """What went wrong, with the seed, the sequence and its calls."""
    out = res.stdout
    for tag in ("VIOLATION", "HANG"):
        i = out.find(tag)
        if i >= 0:
            return out[i:i + 6000] + (sanitizer_report(res.stderr) or "")
    seqs = re.findall(r"^SEQ (\d+)$", out, re.M)
    what = f"{fmu.name}: the fuzzer died with exit status {res.returncode} (seed {seed}"
    if not seqs:
        return f"{what}, before the first sequence)\n{res.stderr[-4000:]}"
    k = seqs[-1]
    replay = run_fuzzer(fmu, "--seed", str(seed), "--sequence", k, "--trace", timeout=HANG_SECONDS + 60)
    calls = "\n".join(replay.stdout.splitlines()[-60:])
    report = sanitizer_report(res.stderr) or res.stderr[-3000:]
    return (f"{what}, sequence {k}). Replay: python tests/fuzz_fmi.py {fmu} --seed {seed} --sequence {k} --trace"
            f"\nlast calls of the replay (exit status {replay.returncode}):\n{calls}\n--- stderr ---\n{report}")


@pytest.mark.parametrize(("name", "version"), TARGETS, ids=TARGET_IDS)
def test_fuzz_campaign(name: str, version: int) -> None:
    """Random call sequences and values: no crash, no hang, every invariant of fuzz_fmi.py holds."""
    fmu = fmu_file(name, version)
    seconds = campaign_seconds()
    out = REPORT / f"{name}-fmi{version}.json"
    out.unlink(missing_ok=True)
    try:
        res = run_fuzzer(fmu, "--seed", str(SEED), "--seconds", f"{seconds:.3f}", "--json", str(out),
                         "--hang-seconds", str(HANG_SECONDS), timeout=seconds + HANG_SECONDS + 120)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"{fmu.name}: the fuzzer did not finish (its watchdog did not fire either): "
                    f"{str(exc.stdout or '')[-2000:]}")
    if res.returncode != 0:
        seqs = len(re.findall(r"^SEQ \d+$", res.stdout, re.M))
        violation = "VIOLATION" in res.stdout or "HANG" in res.stdout
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"fmu": str(fmu), "model": name, "fmi_version": version, "seed": SEED,
                                   "sequences": seqs, "calls": 0, "values": 0, "seconds": seconds,
                                   "crashes": int(not violation), "violations": int(violation)}))
        pytest.fail(explain_failure(fmu, SEED, res))
    report = sanitizer_report(res.stderr)
    assert report is None, report
    stats = json.loads(out.read_text())
    assert stats["sequences"] >= 1 and stats["calls"] > stats["sequences"]


def test_replay_is_deterministic() -> None:
    """A sequence replayed from (seed, index) makes the same calls with the same results."""
    name, version = HARNESS_TARGET
    fmu = fmu_file(name, version)
    runs = [run_fuzzer(fmu, "--seed", "7", "--sequence", "3", "--trace", timeout=120) for _ in range(2)]
    assert runs[0].returncode == 0, runs[0].stdout[-3000:]
    calls = [[line for line in r.stdout.splitlines() if not line.startswith("STATS")] for r in runs]
    assert calls[0] == calls[1]
    assert len(calls[0]) > 10


def test_a_crash_is_reported_with_its_call_sequence(tmp_path: Path) -> None:
    """The harness itself: a process that dies in sequence k is replayed and reported with its calls."""
    name, version = HARNESS_TARGET
    fmu = fmu_file(name, version)
    fake = subprocess.CompletedProcess(args=[], returncode=-11, stdout="SEQ 0\nSEQ 1\nSEQ 2\n", stderr="Segfault")
    msg = explain_failure(fmu, 7, fake)
    assert "sequence 2" in msg and "--seed 7 --sequence 2 --trace" in msg
    assert re.search(r"^i\d+: fmi[23]\w+\(.*expect", msg, re.M), msg  # the replayed calls are in the report
