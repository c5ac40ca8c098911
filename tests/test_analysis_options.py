"""The ``[analysis]`` options of every study are checked before it runs: an unknown key, a wrong type or a
value out of range is a ScenarioError naming the scenario file, ``analysis.<key>``, the value and the
allowed range; every shipped scenario's options are accepted."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from frictionfmu.analyses import OPTIONS, AnalysisContext, load_all, run_analysis
from frictionfmu.analyses.options import Opt, Options
from frictionfmu.scenario import Scenario, ScenarioError, load

ROOT = Path(__file__).resolve().parents[1]
KS = ROOT / "scenarios" / "kim_singh_2005"


def _refused(sc: Scenario, tmp_path: Path, **analysis: Any) -> str:
    """The error message of the study of ``sc`` with ``analysis`` merged into its ``[analysis]`` table (the
    study must refuse before it simulates anything)."""
    bad = replace(sc, analysis={**sc.analysis, **analysis})
    with pytest.raises(ScenarioError) as exc:
        run_analysis(bad, AnalysisContext(out_dir=tmp_path, quick=True))
    return str(exc.value)


# (scenario file, unknown key, wrong type, out of range): each the key, its value and the expected message tail
KS_CASES = [
    ("fig3_5.toml", ("n", 3, "unknown option 'n'; the study 'kim_singh_fig3_5' allows: no options"), None, None),
    ("fig6.toml", ("d_mni", 0.001, "unknown option 'd_mni' (did you mean 'd_min'?); the study 'kim_singh_fig6' "
                   "allows: d_min, d_max, n, n_quick, workers"),
     ("n", "40", "must be an integer >= 3, got str '40'"),
     ("d_min", -0.002, "value -0.002 is out of range: must be > 0")),
    ("fig7.toml", ("omega", 50.0, "unknown option 'omega' (did you mean 'omega_min'?); the study 'kim_singh_fig7' "
                   "allows: omega_min, omega_max, n, omega_quick, workers"),
     ("omega_quick", 77.0, "must be an array of numbers > 0, at least 1 of them, got float 77.0"),
     ("n", 1, "value 1 is out of range: must be >= 2")),
    ("fig8_9.toml", ("k_err", 0.1, "unknown option 'k_err' (did you mean 'k_error'?); the study 'kim_singh_fig8_9' "
                     "allows: k_error, fc_error, n, n_quick, workers"),
     ("workers", 2.5, "must be an integer >= 0, got float 2.5"),
     ("fc_error", 1.0, "value 1.0 is out of range: must be > 0 and < 1")),
    ("sec8_d10mm.toml", ("step", [1e-4], "unknown option 'step' (did you mean 'steps'?); the study 'kim_singh_sec8' "
                         "allows: steps, steps_native, halfway"),
     ("halfway", 1, "must be a boolean, got int 1"),
     ("steps[1]", [1e-4, 0.0], "value 0.0 is out of range: must be > 0")),
    ("successive.toml", ("fc_error", [0.1], "unknown option 'fc_error' (did you mean 'fc_errors'?); the study "
                         "'kim_singh_successive' allows: fc_errors"),
     ("fc_errors[0]", ["10%"], "must be an array of numbers > -1, at least 1 of them, got str '10%'"),
     ("fc_errors[1]", [0.1, -1.0], "value -1.0 is out of range: must be > -1")),
]


@pytest.mark.parametrize("case", KS_CASES, ids=[c[0] for c in KS_CASES])
def test_kim_singh_study_refuses_bad_options_naming_file_key_value_and_range(case: tuple, tmp_path: Path) -> None:
    name, unknown, wrong_type, out_of_range = case
    sc = load(KS / name)
    for bad in (unknown, wrong_type, out_of_range):
        if bad is None:  # the study has no options: an unknown key is the only bad input
            continue
        key, value, tail = bad
        msg = _refused(sc, tmp_path, **{key.split("[")[0]: value})
        assert msg == f"{KS / name}: analysis.{key}: {tail}"
    assert not any(tmp_path.iterdir())  # refused before writing anything


def test_axis_ends_must_increase(tmp_path: Path) -> None:
    sc = load(KS / "fig7.toml")
    assert _refused(sc, tmp_path, omega_min=90.0, omega_max=80.0) == \
        f"{KS / 'fig7.toml'}: analysis.omega_max: value 80.0 is out of range: must be > 90 (analysis.omega_min)"


def test_options_values_defaults_and_conversions() -> None:
    sc = load(KS / "fig6.toml")
    spec = {"a": Opt(float, 1.5), "b": Opt(float), "c": Opt(list, [], item=float),
            "d": Opt(str, "x", choices=("x", "y"))}
    o = Options(replace(sc, analysis={"kind": "k", "b": 2, "c": [1, 2.5]}), spec)
    assert (o["a"], o["b"], o["c"], o["d"]) == (1.5, 2.0, [1.0, 2.5], "x")
    assert type(o["b"]) is float and all(type(x) is float for x in o["c"])  # TOML integers where numbers are asked
    for analysis, tail in (({}, "analysis.b: is required: a number"),
                           ({"b": True}, "analysis.b: must be a number, got bool True"),
                           ({"b": float("nan")}, "analysis.b: value nan is out of range: must be finite, a number"),
                           ({"b": 1.0, "d": "z"}, "analysis.d: value 'z' is out of range: must be one of 'x', 'y'")):
        with pytest.raises(ScenarioError) as exc:
            Options(replace(sc, analysis={"kind": "k", **analysis}), spec)
        assert str(exc.value) == f"{KS / 'fig6.toml'}: {tail}"


def test_every_shipped_scenario_loads_and_its_study_accepts_its_options() -> None:
    studies = load_all()
    files = sorted((ROOT / "scenarios").rglob("*.toml"))
    kinds = set()
    for f in files:
        sc = load(f)
        if not sc.analysis:
            continue
        kind = sc.analysis["kind"]
        assert kind in studies, f
        assert kind in OPTIONS, f"{f}: study {kind!r} declares no options"
        Options(sc, OPTIONS[kind])
        kinds.add(kind)
    assert len(files) >= 18
    # every study of the package (not those a test registers) declares its options and has a shipped scenario
    ours = {k for k, fn in studies.items() if fn.__module__.startswith("frictionfmu.")}
    assert ours <= set(OPTIONS)
    assert kinds == ours
