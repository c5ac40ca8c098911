"""Hostile scenario files (issue 8): whatever the document, ``scenario.load`` / ``scenario.parse`` either
return a :class:`Scenario` or raise a clean :class:`ScenarioError` naming the file, the key and the problem,
never another exception from deep inside.

Inputs (hypothesis): random TOML-shaped documents; the real scenario files under scenarios/ with random
structural mutations (values replaced by values of any TOML type, keys deleted or added, tables turned
into arrays and back); and the same files with random text and byte mutations, loaded from disk.
``SCENARIO_EXAMPLES`` (default 200) sets the examples per property; ``SCENARIO_RANDOM=1`` explores new ones
(the default is derandomised, so that CI runs the same examples every time).
"""

from __future__ import annotations

import datetime as dt
import math
import os
import tomllib
from pathlib import Path
from typing import Any

from frictionfmu.scenario import Scenario, ScenarioError, load, parse
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "scenarios").rglob("*.toml"))
# a small document of every section, in case scenarios/ is empty or misses one
BUILTIN = """
[scenario]
name = "props"
start = 0.0
stop = 0.1
step = 1e-3
fmi_version = 3
[fmus.plant]
fmu = "FrictionMass"
parameters = { m = 1.0, b = 0.1 }
[fmus.ctrl]
fmu = "SampledPController"
parameters = { kp = 0.5, tau = 2e-3, delay = 1 }
[[connections]]
from = "plant.x"
to = "ctrl.x"
[[signals]]
to = "plant.u"
times = [0.0, 0.05]
values = [0.0, 1.0]
[record]
variables = ["plant.x", "ctrl.u"]
[[checks]]
kind = "at_time"
variable = "plant.x"
time = 0.05
expected = "ctrl.u"
tol = 1e-9
[[checks]]
kind = "max_abs"
variable = "plant.v"
t0 = 0.0
t1 = 0.1
bound = 1.0
[analysis]
kind = "whatever"
[sweep]
mode = "monte_carlo"
samples = 4
seed = 1
metrics = ["final(plant.x)", "at(plant.x, 0.05)", "checks_failed"]
[sweep.parameters."ctrl.kp"]
distribution = "uniform"
low = 0.1
high = 1.0
"""
TEXTS = [BUILTIN] + [p.read_text() for p in FILES]
DOCS = [tomllib.loads(t) for t in TEXTS]
KNOWN_KEYS = ["scenario", "fmus", "connections", "signals", "record", "checks", "analysis", "sweep", "name",
              "start", "stop", "step", "fmi_version", "fmu", "parameters", "from", "to", "times", "values", "kind",
              "variable", "expected", "tol", "time", "t0", "t1", "bound", "other", "reference", "mode", "metrics",
              "samples", "seed", "distribution", "low", "high", "mean", "std", "num", "plant", "ctrl", "plant.x",
              "ctrl.kp", "variables", "description", "paper"]
EXAMPLES = int(os.environ.get("SCENARIO_EXAMPLES", "200"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=os.environ.get("SCENARIO_RANDOM") != "1",
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large], database=None)

# --- TOML-shaped values: what tomllib can return ---
keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(max_size=12))
scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-(10**400), max_value=10**400),  # tomllib does not bound integers
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 1.7976931348623157e308, math.inf, -math.inf, math.nan]),
    st.booleans(),
    st.text(max_size=30),
    st.sampled_from(["plant.x", "ctrl.u", "ctrl.kp", "final(plant.x)", "at(plant.x, 1e999)", "grid",
                     "monte_carlo", "uniform", "normal", "linspace", "at_time", "final", "FrictionMass", "a.b.c",
                     ".", "", "x" * 300]),
    st.datetimes(), st.dates(), st.times(),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                       st.dictionaries(keys, inner, max_size=5)), max_leaves=25)
documents = st.dictionaries(keys, values, max_size=8)


def check_outcome(call: Any, file: Path) -> None:
    """``call()`` returns a Scenario or raises a ScenarioError that names the file, a key and a problem."""
    try:
        sc = call()
    except ScenarioError as exc:
        assert exc.file == str(file) and str(file) in str(exc)
        assert isinstance(exc.key, str) and exc.problem, repr(exc)  # a key may be "" (a valid TOML key)
        return
    assert isinstance(sc, Scenario)
    assert math.isfinite(sc.start) and math.isfinite(sc.stop) and 0 < sc.step <= sc.stop - sc.start


@SETTINGS
@given(documents)
def test_random_documents_give_only_scenario_errors(doc: dict[str, Any]) -> None:
    check_outcome(lambda: parse(doc, Path("random.toml")), Path("random.toml"))


def _paths(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value inside a document (keys of tables, indices of arrays)."""
    out = [path]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*path, i))
    return out


def _copy(node: Any) -> Any:
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


def _mutate(doc: dict[str, Any], ops: list[tuple[int, str, Any, str]]) -> dict[str, Any]:
    doc = _copy(doc)
    for where, kind, value, key in ops:
        paths = _paths(doc)[1:]
        if not paths:
            doc[key] = value
            continue
        path = paths[where % len(paths)]
        parent: Any = doc
        for p in path[:-1]:
            parent = parent[p]
        last = path[-1]
        if kind == "replace":
            parent[last] = value
        elif kind == "delete":
            del parent[last]
        elif kind == "add" and isinstance(parent[last], dict):
            parent[last][key] = value
        elif kind == "add" and isinstance(parent[last], list):
            parent[last].append(value)
        elif kind == "wrap":
            parent[last] = [parent[last]]
        elif kind == "unwrap" and isinstance(parent[last], list) and parent[last]:
            parent[last] = parent[last][0]
        elif kind == "stringify":
            parent[last] = str(parent[last])
        elif kind == "negate" and isinstance(parent[last], int | float) and not isinstance(parent[last], bool):
            try:
                parent[last] = -parent[last] if value is None else -parent[last] * 10.0**300
            except OverflowError:  # an integer beyond the float range: negated only
                parent[last] = -parent[last]
    return doc


ops = st.lists(st.tuples(st.integers(0, 10**6),
                         st.sampled_from(["replace", "delete", "add", "wrap", "unwrap", "stringify", "negate"]),
                         values, keys), min_size=1, max_size=4)


@SETTINGS
@given(st.sampled_from(range(len(DOCS))), ops)
def test_mutated_real_scenarios_give_only_scenario_errors(i: int, mutations: list[Any]) -> None:
    doc = _mutate(DOCS[i], mutations)
    check_outcome(lambda: parse(doc, Path(f"mutated{i}.toml")), Path(f"mutated{i}.toml"))


def _mutate_text(data: bytes, edits: list[tuple[int, int, str, bytes]]) -> bytes:
    for where, length, kind, chunk in edits:
        i = where % (len(data) + 1)
        if kind == "delete":
            data = data[:i] + data[i + length:]
        elif kind == "insert":
            data = data[:i] + chunk + data[i:]
        elif kind == "overwrite":
            data = data[:i] + chunk + data[i + len(chunk):]
        elif kind == "truncate":
            data = data[:i]
        elif kind == "duplicate_line":
            lines = data.split(b"\n")
            j = where % len(lines)
            lines.insert(j, lines[j])
            data = b"\n".join(lines)
        elif kind == "nest":
            data = data[:i] + b"[" * length * 50 + data[i:]
    return data


chunks = st.one_of(st.binary(max_size=8), st.sampled_from(
    [b"=", b"[", b"]", b"[[", b"]]", b"\"", b"'''", b"{", b"}", b",", b"\n", b"#", b".", b"1e999", b"nan", b"-inf",
     b"999999999999999999999999999999", b"\xff\xfe", b"\xc3", b"\x00", b"true", b"1979-05-27T07:32:00Z",
     b"[fmus.x]\nfmu = 1\n", b"[[checks]]\nkind = \"final\"\n", b"a = [" * 300]),
    st.text(max_size=8).map(lambda s: s.encode()))
edits = st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 40),
                           st.sampled_from(["delete", "insert", "overwrite", "truncate", "duplicate_line", "nest"]),
                           chunks), min_size=1, max_size=4)


@SETTINGS
@given(st.sampled_from(range(len(TEXTS))), edits)
def test_text_mutations_of_real_files_give_only_scenario_errors(tmp_path_factory: Any, i: int,
                                                                  changes: list[Any]) -> None:
    f = tmp_path_factory.mktemp("sc") / "mutated.toml"
    f.write_bytes(_mutate_text(TEXTS[i].encode(), changes))
    check_outcome(lambda: load(f), f)


def test_the_real_files_load() -> None:
    """The unmutated inputs are valid (so the mutations start from documents that get deep)."""
    for t in TEXTS[:1]:
        assert isinstance(parse(tomllib.loads(t), Path("builtin.toml")), Scenario)
    for p in FILES:
        assert isinstance(load(p), Scenario)


def test_known_hostile_inputs(tmp_path: Path) -> None:
    """Cases the properties found or might miss: each is a clean ScenarioError."""
    base = tomllib.loads(BUILTIN)
    cases: list[tuple[str, Any]] = [
        ("huge integer step", {**base, "scenario": {**base["scenario"], "step": 10**400}}),
        ("huge integer signal time", {**base, "signals": [{"to": "plant.u", "times": [0, 10**400],
                                                           "values": [0, 1]}]}),
        ("datetime stop", {**base, "scenario": {**base["scenario"], "stop": dt.datetime(2000, 1, 1)}}),
        ("huge integer parameter", {**base, "fmus": {"plant": {"fmu": "FrictionMass", "parameters": {"m": 10**400}}}}),
    ]
    for what, doc in cases:
        try:
            parse(doc, Path("case.toml"))
        except ScenarioError:
            continue
        except Exception as exc:  # pragma: no cover - the failure being tested for
            raise AssertionError(f"{what}: {type(exc).__name__}: {exc}") from exc
    for what, data in [("invalid UTF-8", b"[scenario]\nname = \"\xff\"\n"),
                       ("deep nesting", b"a = " + b"[" * 5000 + b"]" * 5000),
                       ("NUL byte", b"[scenario]\x00\n"),
                       ("5000-digit integer", b"[scenario]\nstop = " + b"9" * 5000 + b"\n"),
                       ("a directory", None)]:
        f = tmp_path / "x.toml"
        if data is None:
            f = tmp_path / "dir.toml"
            f.mkdir()
        else:
            f.write_bytes(data)
        try:
            load(f)
        except ScenarioError as exc:
            assert str(f) in str(exc), what
        except Exception as exc:  # pragma: no cover
            raise AssertionError(f"{what}: {type(exc).__name__}: {exc}") from exc
