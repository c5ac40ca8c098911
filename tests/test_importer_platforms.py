"""Every platform's binary, loaded by our own C importer (tests/c/fmi_importer.c), behaves as specified and as
the Linux x86_64 build (issue 14).

Per target (Linux x86_64 natively, Windows x86_64 under wine, Linux aarch64 under qemu-aarch64), for every FMU
and FMI version: the conformance sequences (life cycle, illegal calls, FMU state get/set and serialization);
closed forms computed here, independently of the C code (FrictionMass slide to rest and breakaway under a
ramp, FloatingOscillator free vibration with mass 1 stuck and frictionless); and every printed value against the
Linux x86_64 build within 1e-12 relative (integers exactly). Under wine the DLLs use mingw-w64's libm (linked in)
and msvcrt's acos/cosh/sinh/_hypot instead of glibc: in the stuck-mass case (the paper's k) 3 values near zero
crossings differ by one ulp (``python tests/cross_importer.py`` prints the counts).

All jobs of a target run in one importer process, once per test session (shared by the xdist workers).
"""

from __future__ import annotations

import fcntl
import json
import math
from collections.abc import Callable

import cross_importer as ci
import pytest
from conftest import BUILD, MODELS

RESULT = dict[str, tuple[int, list[str]]]
CHECKS = {"instantiate", "doStep_before_initialization", "initialize", "fixed_parameter_after_initialization",
          "output_set", "unknown_value_reference", "zero_step", "negative_step", "doStep", "doStep_wrong_time",
          "terminate", "terminate_twice", "doStep_after_terminate", "reset", "usable_after_reset",
          "terminate_after_reset", "wrong_token_refused", "state_get_set_repeats_the_run",
          "serialized_state_repeats_the_run_in_another_instance", "corrupted_state_refused", "flipped_byte_refused"}
REL = 1e-12  # cross-platform agreement, relative to each value
CLOSED = 1e-12  # closed forms: relative to the largest magnitude of the signal over the run


@pytest.fixture(scope="session")
def platform(tmp_path_factory: pytest.TempPathFactory, worker_id: str) -> Callable[[str], RESULT]:
    """target name -> its job results, computed once per session (under a lock shared by xdist workers)."""
    root = tmp_path_factory.getbasetemp()
    if worker_id != "master":
        root = root.parent
    memo: dict[str, RESULT] = {}

    def get(name: str) -> RESULT:
        if name in memo:
            return memo[name]
        cache = root / f"importer-{name}.json"
        with open(root / f"importer-{name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not cache.exists():
                try:
                    data: dict = {"jobs": ci.run_target(ci.TARGETS[name], BUILD, MODELS, ci.fmi_headers(),
                                                        root / f"importer-{name}")}
                except (AssertionError, OSError) as exc:
                    data = {"error": f"{type(exc).__name__}: {exc}"}
                cache.write_text(json.dumps(data))
            data = json.loads(cache.read_text())
        if "error" in data:
            pytest.fail(f"{name}: {data['error']}")
        memo[name] = {k: (rc, lines) for k, (rc, lines) in data["jobs"].items()}
        return memo[name]

    return get


ALL = [(t, m, v) for t in ci.TARGETS for m in MODELS for v in (2, 3)]


@pytest.mark.parametrize(("target", "model", "version"), ALL, ids=[f"{t}-{m}-fmi{v}" for t, m, v in ALL])
def test_conformance_sequences(platform: Callable[[str], RESULT], target: str, model: str, version: int) -> None:
    rc, lines = platform(target)[f"{model}-fmi{version}-conform"]
    failed = [line for line in lines if not line.startswith("ok ")]
    assert not failed and rc == 0, f"{target} {model} FMI {version}: exit {rc}\n" + "\n".join(failed)
    assert {line[3:] for line in lines} == CHECKS


# --- closed forms, written from the equations of motion (not from the C code) ---


def slide_to_rest(t: float, p: dict[str, float]) -> dict[str, float]:
    """m v' = -b v - fc from v0 > 0 until v = 0, then rest (u = 0, fs = fc)."""
    m, b, fc, x0, v0 = p["m"], p["b"], p["fc"], p["x0"], p["v0"]
    k, vinf = b / m, fc / b
    t_stop = math.log1p(v0 / vinf) / k
    s = min(t, t_stop)
    x = x0 + (v0 + vinf) * (-math.expm1(-k * s)) / k - vinf * s
    v = (v0 + vinf) * math.exp(-k * s) - vinf if t < t_stop else 0.0
    return {"x": x, "v": v, "mode": 1.0 if t < t_stop else 0.0, "events": 0.0 if t < t_stop else 1.0,
            "t_event": -1.0 if t < t_stop else t_stop}


def breakaway(t: float, p: dict[str, float], rate: float) -> dict[str, float]:
    """Stuck (f = u = rate t) until u reaches fs at t_b = fs / rate, then m v' = rate t - fc - b v."""
    m, b, fc, fs, x0 = p["m"], p["b"], p["fc"], p["fs"], p["x0"]
    tb = fs / rate
    if t <= tb:
        return {"x": x0, "v": 0.0, "f": rate * t, "mode": 0.0, "events": 0.0, "t_event": -1.0}
    k = b / m

    def vp(s: float) -> float:  # particular solution of m v' + b v = rate s - fc
        return (rate * s - fc) / b - rate * m / b**2

    tau = t - tb
    v = vp(t) - vp(tb) * math.exp(-k * tau)
    x = (x0 + rate * (t * t - tb * tb) / (2 * b) - (fc / b + rate * m / b**2) * tau
         - vp(tb) * (-math.expm1(-k * tau)) / k)
    return {"x": x, "v": v, "f": fc, "mode": 1.0, "events": 1.0, "t_event": tb}


def mass1_stuck(t: float, p: dict[str, float]) -> dict[str, float]:
    """Mass 1 held by static friction (k |x2| <= fs): mass 2 oscillates alone at sqrt(k / m2)."""
    w = math.sqrt(p["k"] / p["m2"])
    x2 = p["x2_0"] * math.cos(w * t)
    return {"x1": 0.0, "v1": 0.0, "x2": x2, "v2": -p["x2_0"] * w * math.sin(w * t), "spring_force": p["k"] * x2,
            "mode": 0.0, "events": 0.0}


def frictionless(t: float, p: dict[str, float]) -> dict[str, float]:
    """No friction: the centre of mass moves uniformly, the stretch r = x2 - x1 oscillates at
    sqrt(k (m1 + m2) / (m1 m2)) from r(0) = 0."""
    m1, m2, k = p["m1"], p["m2"], p["k"]
    mt = m1 + m2
    vc = (m1 * p["v1_0"] + m2 * p["v2_0"]) / mt
    om = math.sqrt(k * mt / (m1 * m2))
    dr0 = p["v2_0"] - p["v1_0"]
    r, dr = dr0 / om * math.sin(om * t), dr0 * math.cos(om * t)
    return {"x1": vc * t - m2 / mt * r, "v1": vc - m2 / mt * dr, "x2": vc * t + m1 / mt * r,
            "v2": vc + m1 / mt * dr, "theta": vc * t, "dtheta": vc, "q": m1 / mt * r, "dq": m1 / mt * dr,
            "spring_force": k * r}


def closed_form(case: str, t: float) -> dict[str, float]:
    c = ci.CASES[case]
    if case == "FrictionMass-slide_to_rest":
        return slide_to_rest(t, c["set"])
    if case == "FrictionMass-breakaway":
        return breakaway(t, c["set"], c["ramp"])
    if case == "FloatingOscillator-mass1_stuck":
        return mass1_stuck(t, c["set"])
    return frictionless(t, c["set"])


CASES = [(t, c, v) for t in ci.TARGETS for c in ci.CASES for v in (2, 3)]


def _columns(model: str) -> tuple[str, ...]:
    job = next(j for j in ci.jobs(BUILD, [model]) if j.columns)
    return ("t", *job.columns)


@pytest.mark.parametrize(("target", "case", "version"), CASES, ids=[f"{t}-{c}-fmi{v}" for t, c, v in CASES])
def test_closed_form(platform: Callable[[str], RESULT], target: str, case: str, version: int) -> None:
    rc, lines = platform(target)[f"{case}-fmi{version}"]
    assert rc == 0, f"{target} {case} FMI {version}: importer exit {rc}"
    cols = _columns(ci.CASES[case]["model"])
    rows = [dict(zip(cols, r, strict=True)) for r in ci.table(lines)]
    assert len(rows) == ci.CASES[case]["n"] + 1
    expect = [closed_form(case, r["t"]) for r in rows]
    for name in expect[0]:
        scale = max(abs(e[name]) for e in expect) or 1.0
        worst = max(abs(r[name] - e[name]) for r, e in zip(rows, expect, strict=True))
        exact = name in ("mode", "events")
        assert worst <= (0.0 if exact else CLOSED * scale), (
            f"{target} {case} FMI {version}: {name} off its closed form by {worst:.3e} (scale {scale:.3e})")


RUNS = [(t, m, v) for t in ci.TARGETS if t != ci.REFERENCE for m in MODELS for v in (2, 3)]


@pytest.mark.parametrize(("target", "model", "version"), RUNS, ids=[f"{t}-{m}-fmi{v}" for t, m, v in RUNS])
def test_same_results_as_linux_x86_64(platform: Callable[[str], RESULT], target: str, model: str,
                                      version: int) -> None:
    ref, got = platform(ci.REFERENCE), platform(target)
    keys = [j.key for j in ci.jobs(BUILD, [model]) if j.version == version and j.columns]
    assert f"{model}-fmi{version}-default" in keys
    for key in keys:
        a, b = ci.table(ref[key][1]), ci.table(got[key][1])
        assert got[key][0] == 0 and len(a) == len(b) and len(a) > 1, f"{target} {key}: exit {got[key][0]}"
        for i, (ra, rb) in enumerate(zip(a, b, strict=True)):
            for j, (x, y) in enumerate(zip(ra, rb, strict=True)):
                assert abs(x - y) <= REL * max(abs(x), abs(y)), (
                    f"{target} {key} row {i} column {j}: {x!r} on Linux x86_64, {y!r} here")
