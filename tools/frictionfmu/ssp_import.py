"""Read an SSP 1.0 archive (ours or another tool's) into a :class:`~frictionfmu.scenario.Scenario`, so it
runs through the normal runner path (``frictionfmu run model.ssp``).

What is read:

- ``SystemStructure.ssd`` (validated against the SSP 1.0 schema), one System of FMU Components (FMI 2.0
  or 3.0 co-simulation), their Connectors (checked against each FMU's modelDescription: the variable
  exists, the type and the direction agree) and the Connections between them;
- ParameterBindings on the System and on each Component, from ``.ssv`` files (``source``) or inline
  ``ParameterValues``, with the ``prefix`` prepended to every name. Precedence as the standard says: at one
  level a later binding wins; a System binding wins over a Component's;
- ``DefaultExperiment`` ``startTime`` / ``stopTime``; the step from our annotation
  (``org.frictionfmu.scenario``), else the OSP one (``com.opensimulationplatform`` baseStepSize), else the
  System's ``SimulationInformation/FixedStepMaster@stepSize``; the [[signals]] tables and the recorded
  variables and the [[checks]] from our annotation (default: every output connector, no checks).

Anything else the archive relies on (nested Systems, SignalDictionaries, ParameterMappings, transformations
on a Connection, System input connectors with no driver, parameters that no variable takes) is refused
with a :class:`ScenarioError` naming the archive, the element and the attribute. The standard lets a
binding's unmatched names be ignored; we refuse them, so that no value is silently dropped.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from lxml import etree  # fmpy's dependency

from . import scratch
from .scenario import Connection, FmuSpec, Scenario, ScenarioError, Signal, parse
from .ssp_format import (
    FMU_MIME,
    FX_TYPE,
    OSP_TYPE,
    SSD_NAME,
    SSP_TYPE,
    SSV_MIME,
    VALUE_TYPES,
    parse_value,
    q,
    schema_errors,
)

FX_LOCAL = "Scenario"


@dataclass(frozen=True)
class _Var:
    type: str  # SSP type name
    causality: str
    variability: str


_UNPACKED: dict[tuple[int, str], Path] = {}  # (pid, digest of the archive's bytes) -> its unpacked copy


def _unpack(path: Path) -> Path:
    """The archive's content in a ``frictionfmu-ssp-*`` scratch directory of this process (removed at its exit:
    the scenario's FMU files are in it), unpacked once per process for the same bytes."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(path, "(file)", f"cannot be read: {exc.strerror}") from None
    key = (os.getpid(), hashlib.sha256(data).hexdigest())
    if key not in _UNPACKED:
        try:
            _UNPACKED[key] = scratch.unzip(path, "ssp")
        except scratch.UnsafeEntryError as exc:
            raise ScenarioError(path, exc.entry, "an archive entry outside the archive's root is refused") from None
        except zipfile.BadZipFile:
            raise ScenarioError(path, "(file)", "is not an SSP archive (not a ZIP file)") from None
    return _UNPACKED[key]


class _Reader:
    def __init__(self, file: Path, root: Path) -> None:
        self.file, self.root = file, root

    def err(self, key: str, problem: str) -> ScenarioError:
        return ScenarioError(self.file, key, problem)

    def parse_xml(self, rel: str, key: str, kind: str) -> Any:
        p = self.root / rel
        if not p.is_file():
            raise self.err(key, f"{rel!r} is not in the archive")
        raw = p.read_bytes()
        try:
            doc = etree.fromstring(raw)
        except etree.XMLSyntaxError as exc:
            raise self.err(rel, f"not well-formed XML: {exc}") from None
        errs = schema_errors(raw, kind)
        if errs:
            raise self.err(rel, "does not validate against the SSP 1.0 schema: " + "; ".join(errs[:3]))
        return doc


def _local(el: Any) -> str:
    return str(el.tag).split("}")[-1]


def _model_vars(md: Any) -> dict[str, _Var]:
    return {v.name: _Var(SSP_TYPE.get(v.type, v.type), v.causality, v.variability or "") for v in md.modelVariables}


def load_ssp(path: str | Path) -> Scenario:
    """Read the SSP archive at ``path`` into a Scenario (its FMUs unpacked in a scratch directory of this
    process, :func:`_unpack`)."""
    file = Path(path)
    rd = _Reader(file, _unpack(file))
    ssd = rd.parse_xml(SSD_NAME, SSD_NAME, "ssd")
    system = ssd.find(q("ssd", "System"))
    sname = system.get("name")
    skey = f"System[{sname}]"

    # --- elements ---
    elements = system.find(q("ssd", "Elements"))
    comps = [] if elements is None else list(elements)
    if not comps:
        raise rd.err(f"{skey}/Elements", "the System has no Component")
    fmus: dict[str, FmuSpec] = {}
    vars_of: dict[str, dict[str, _Var]] = {}
    model_of: dict[str, str] = {}
    connectors: dict[str, dict[str, tuple[str, str]]] = {}  # instance -> connector -> (kind, type)
    versions: set[int] = set()
    for el in comps:
        kind = _local(el)
        name = el.get("name")
        key = f"{skey}/Elements/{kind}[{name}]"
        if kind != "Component":
            raise rd.err(key, f"unsupported feature: a {kind} element (our master runs one flat System of FMU "
                              "Components)")
        if not name.isidentifier():
            raise rd.err(f"{key}@name", f"unsupported: component name {name!r} must be an identifier (letters, "
                                        "digits, '_') for our master's 'instance.variable' names")
        if el.get("type", FMU_MIME) != FMU_MIME:
            raise rd.err(f"{key}@type", f"unsupported component type {el.get('type')!r}; only {FMU_MIME}")
        impl = el.get("implementation", "any")
        if impl not in ("any", "CoSimulation"):
            raise rd.err(f"{key}@implementation", f"unsupported: {impl!r}; our master runs CoSimulation FMUs")
        src = el.get("source")
        fmu = rd.root / src
        if "://" in src or not fmu.is_file():
            raise rd.err(f"{key}@source", f"FMU {src!r} is not in the archive")
        try:
            md = read_model_description(str(fmu), validate=False)
        except Exception as exc:
            raise rd.err(f"{key}@source", f"{src!r} is not a readable FMU: {exc}") from None
        if md.coSimulation is None:
            raise rd.err(f"{key}@source", f"{src!r} has no co-simulation interface")
        versions.add(int(md.fmiVersion.split(".")[0]))
        vs = _model_vars(md)
        bad = [v for v in vs if "." in v or "[" in v]
        vars_of[name], model_of[name] = vs, md.modelName
        fmus[name] = FmuSpec(name, str(fmu.resolve()), {})
        connectors[name] = {}
        for c in el.findall(f"{q('ssd', 'Connectors')}/{q('ssd', 'Connector')}"):
            cname, ckind = c.get("name"), c.get("kind")
            ckey = f"{key}/Connectors/Connector[{cname}]"
            if cname in bad:
                raise rd.err(f"{ckey}@name", f"unsupported: variable name {cname!r} (our master's names are "
                                             "'instance.variable' with an identifier variable)")
            if cname not in vs:
                raise rd.err(f"{ckey}@name", f"unknown connector: {md.modelName} ({name}) has no variable "
                                             f"{cname!r}")
            tel = [t for t in c if _local(t) in SSP_TYPE.values()]
            ctype = _local(tel[0]) if tel else vs[cname].type
            if ctype not in VALUE_TYPES:
                raise rd.err(f"{ckey}/{ctype}", f"unsupported feature: a {ctype} connector (our master moves "
                                                "Real, Integer and Boolean values)")
            if ctype != vs[cname].type:
                raise rd.err(f"{ckey}/{ctype}", f"type mismatch: the connector is {ctype}, {name}.{cname} is "
                                                f"{vs[cname].type} in {md.modelName}")
            want = {"input": ("input",), "output": ("output",), "parameter": ("parameter",),
                    "calculatedParameter": ("calculatedParameter",), "inout": ()}.get(ckind, ())
            if vs[cname].causality not in want:
                raise rd.err(f"{ckey}@kind", f"the connector is kind {ckind!r}, {name}.{cname} has causality "
                                             f"{vs[cname].causality!r}")
            connectors[name][cname] = (ckind, ctype)
    if len(versions) != 1:
        raise rd.err(f"{skey}/Elements", f"unsupported: the FMUs mix FMI versions {sorted(versions)}")

    # --- system connectors, annotations ---
    sys_conn = {c.get("name"): (c.get("kind"), c) for c in
                system.findall(f"{q('ssd', 'Connectors')}/{q('ssd', 'Connector')}")}
    fx = _annotation(ssd.find(q("ssd", "DefaultExperiment")), FX_TYPE)
    fx_el = None if fx is None else next((e for e in fx if _local(e) == FX_LOCAL), None)
    tables: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {}
    table_opts: dict[str, dict[str, str]] = {}
    if fx_el is not None:
        for i, s in enumerate(e for e in fx_el if _local(e) == "Signal"):
            key = f"DefaultExperiment/Annotations/Annotation[{FX_TYPE}]/Signal[{i}]"
            try:
                ts = tuple(float(x) for x in s.get("times", "").split())
                vals = tuple(float(x) for x in s.get("values", "").split())
            except ValueError:
                raise rd.err(key, "times and values must be numbers") from None
            if not ts or len(ts) != len(vals) or any(b <= a for a, b in itertools.pairwise(ts)):
                raise rd.err(key, "times must be strictly increasing, with one value per time")
            tables[s.get("to", "")] = (ts, vals)
            table_opts[s.get("to", "")] = {k: s.get(k) for k in ("interpolation", "rate_to") if s.get(k)}

    # --- connections ---
    connections: list[Connection] = []
    signals: list[Signal] = []
    sys_records: list[str] = []
    driven: set[str] = set()
    conns = system.find(q("ssd", "Connections"))
    for i, c in enumerate([] if conns is None else list(conns)):
        key = f"{skey}/Connections/Connection[{i}]"
        extra = [_local(t) for t in c if _local(t) not in ("ConnectionGeometry", "Annotations")]
        if extra:
            raise rd.err(f"{key}/{extra[0]}", f"unsupported feature: {extra[0]} on a connection")
        se, sc_, ee, ec = (c.get(a) for a in ("startElement", "startConnector", "endElement", "endConnector"))
        ends = []
        for el_, cn, side in ((se, sc_, "start"), (ee, ec, "end")):
            if el_ is None:
                if cn not in sys_conn:
                    raise rd.err(f"{key}@{side}Connector", f"unknown connector: the System has no connector {cn!r}")
                ends.append(None)
                continue
            if el_ not in connectors:
                raise rd.err(f"{key}@{side}Element", f"no element named {el_!r}")
            if cn not in connectors[el_]:
                raise rd.err(f"{key}@{side}Connector", f"unknown connector: {el_} declares no connector {cn!r}")
            ends.append(f"{el_}.{cn}")
        src, dst = ends
        if src is not None and dst is not None:
            (ks, ts_), (kd, td) = connectors[se][sc_], connectors[ee][ec]
            if ks != "output" or kd != "input":
                raise rd.err(key, f"unsupported: {src} ({ks}) -> {dst} ({kd}); our master connects an output "
                                  "to an input")
            if ts_ != td:
                raise rd.err(key, f"type mismatch: {src} is {ts_}, {dst} is {td}")
            if dst in driven:
                raise rd.err(f"{key}@endConnector", f"input {dst} is connected twice")
            driven.add(dst)
            connections.append(Connection(src, dst))
        elif src is not None:  # component -> system output: recorded
            sys_records.append(src)
        elif dst is not None:  # system input -> component input: needs a table
            if dst not in tables:
                raise rd.err(f"{key}@startConnector", f"unsupported: System input {sc_!r} drives {dst} but "
                                                      "nothing drives it (our runner takes System inputs only "
                                                      f"from a Signal table in the {FX_TYPE} annotation)")
    for dst, (ts, vals) in tables.items():
        inst, _, var = dst.partition(".")
        if inst not in vars_of or vars_of[inst].get(var, _Var("", "", "")).causality != "input":
            raise rd.err(f"DefaultExperiment/Annotations/Annotation[{FX_TYPE}]/Signal@to",
                         f"{dst!r} is not an input of a component")
        if dst in driven:
            raise rd.err(f"DefaultExperiment/Annotations/Annotation[{FX_TYPE}]/Signal@to",
                         f"{dst} is connected and also driven by a table")
        signals.append(Signal(dst, ts, vals))

    # --- parameters ---
    values: dict[str, dict[str, float]] = {i: {} for i in fmus}
    for inst, el in zip(fmus, comps, strict=True):
        for ref, val in _bindings(rd, el, f"{skey}/Elements/Component[{inst}]", inst, vars_of):
            values[inst][ref.split(".", 1)[1]] = val
    for ref, val in _bindings(rd, system, skey, None, vars_of):  # the System's win
        i, v = ref.split(".", 1)
        values[i][v] = val
    fmus = {i: FmuSpec(i, f.fmu, values[i]) for i, f in fmus.items()}

    # --- experiment ---
    de = ssd.find(q("ssd", "DefaultExperiment"))
    start = _float(rd, de, "startTime", "DefaultExperiment@startTime", 0.0)
    stop = _float(rd, de, "stopTime", "DefaultExperiment@stopTime", None)
    step = _step(rd, system, de, fx_el)
    if not stop > start:
        raise rd.err("DefaultExperiment@stopTime", f"{stop} must be > startTime = {start}")
    if not 0 < step <= stop - start:
        raise rd.err("step size", f"{step} must satisfy 0 < step <= stopTime - startTime = {stop - start}")
    record_text = None if fx_el is None else fx_el.get("record")
    if record_text:
        record = record_text.split()
        for r in record:
            i, _, v = r.partition(".")
            if v not in vars_of.get(i, {}):
                raise rd.err(f"DefaultExperiment/Annotations/Annotation[{FX_TYPE}]@record",
                             f"{r!r} names no variable of a component")
    else:
        record = [f"{i}.{n}" for i, cs in connectors.items() for n, (k, _) in cs.items() if k == "output"]
        record += [r for r in sys_records if r not in record]
    checks = []
    for i, c in enumerate(() if fx_el is None else (e for e in fx_el if _local(e) == "Check")):
        try:
            opts = json.loads(c.get("options", "{}"))
        except ValueError:
            raise rd.err(f"DefaultExperiment/Annotations/Annotation[{FX_TYPE}]/Check[{i}]@options",
                         "is not JSON") from None
        checks.append({"name": c.get("name", ""), "kind": c.get("kind", ""), "variable": c.get("variable", ""),
                       **(opts if isinstance(opts, dict) else {})})
    name = re.sub(r"[^A-Za-z0-9_-]", "_", ssd.get("name") or sname or file.stem)
    # the scenario rules (names, ranges, the checks' keys) in their one place: scenario.parse
    data: dict[str, Any] = {
        "scenario": {"name": name, "description": system.get("description", ""), "start": start, "stop": stop,
                     "step": step, "fmi_version": versions.pop()},
        "fmus": {i: {"fmu": f.fmu, "parameters": f.parameters} for i, f in fmus.items()},
        "connections": [{"from": c.src, "to": c.dst} for c in connections],
        "signals": [{"to": sg.dst, "times": list(sg.times), "values": list(sg.values), **table_opts[sg.dst]}
                    for sg in signals],
        "record": {"variables": record}, "checks": checks}
    return parse(data, file)


def _annotation(parent: Any, type_: str) -> Any:
    if parent is None:
        return None
    for a in parent.findall(f"{q('ssd', 'Annotations')}/{q('ssc', 'Annotation')}"):
        if a.get("type") == type_:
            return a
    return None


def _float(rd: _Reader, el: Any, attr: str, key: str, default: float | None) -> float:
    text = None if el is None else el.get(attr)
    if text is None:
        if default is None:
            raise rd.err(key, "is required by our runner (the SSD gives no stop time)")
        return default
    return float(text)  # the schema made it an xs:double


def _step(rd: _Reader, system: Any, de: Any, fx_el: Any) -> float:
    if fx_el is not None and fx_el.get("stepSize"):
        return float(fx_el.get("stepSize"))
    osp = _annotation(de, OSP_TYPE)
    if osp is not None:
        for alg in osp.iter():
            if _local(alg) == "FixedStepAlgorithm" and alg.get("baseStepSize"):
                return float(alg.get("baseStepSize"))
    for si in system.findall(f"{q('ssd', 'SimulationInformation')}/{q('ssd', 'FixedStepMaster')}"):
        if si.get("stepSize"):
            return float(si.get("stepSize"))
    raise rd.err("DefaultExperiment", f"no communication step size: our runner reads it from the {FX_TYPE} "
                                      f"annotation (stepSize), the {OSP_TYPE} annotation (osp:FixedStepAlgorithm "
                                      "baseStepSize) or System/SimulationInformation/FixedStepMaster@stepSize")


def _bindings(rd: _Reader, el: Any, key: str, inst: str | None,
              vars_of: dict[str, dict[str, _Var]]) -> list[tuple[str, float]]:
    """The (``instance.variable``, value) pairs of ``el``'s ParameterBindings, in document order (later ones
    win); ``inst`` is the component (names relative to it) or None for the System (qualified names)."""
    out: list[tuple[str, float]] = []
    for j, b in enumerate(el.findall(f"{q('ssd', 'ParameterBindings')}/{q('ssd', 'ParameterBinding')}")):
        bkey = f"{key}/ParameterBindings/ParameterBinding[{j}]"
        if b.get("type", SSV_MIME) != SSV_MIME:
            raise rd.err(f"{bkey}@type", f"unsupported parameter source type {b.get('type')!r}; only {SSV_MIME}")
        if b.find(q("ssd", "ParameterMapping")) is not None:
            raise rd.err(f"{bkey}/ParameterMapping", "unsupported feature: ParameterMapping")
        if b.get("sourceBase", "SSD") != "SSD":
            raise rd.err(f"{bkey}@sourceBase", "unsupported: parameter sources inside a component")
        prefix = b.get("prefix", "")
        src = b.get("source")
        if src is not None:
            if "://" in src:
                raise rd.err(f"{bkey}@source", f"unsupported: remote parameter source {src!r}")
            ps = rd.parse_xml(src, f"{bkey}@source", "ssv")
            where = src
        else:
            pv = b.find(q("ssd", "ParameterValues"))
            ps = None if pv is None else pv.find(q("ssv", "ParameterSet"))
            if ps is None:
                raise rd.err(bkey, "has neither a source nor inline ParameterValues/ssv:ParameterSet")
            where = f"{bkey}/ParameterValues"
        for p in ps.findall(f"{q('ssv', 'Parameters')}/{q('ssv', 'Parameter')}"):
            pname = prefix + p.get("name")
            pkey = f"{where}: Parameter[{p.get('name')}]"
            full = f"{inst}.{pname}" if inst is not None else pname
            i, _, var = full.partition(".")
            if i not in vars_of or var not in vars_of[i]:
                what = f"component {i} has no variable {var!r}" if i in vars_of else \
                    f"{full!r} names no component variable ('instance.variable' at the System)"
                raise rd.err(f"{pkey}@name", f"{what} (prefix {prefix!r})")
            v = vars_of[i][var]
            if v.causality not in ("parameter", "input") or v.variability == "constant":
                raise rd.err(f"{pkey}@name", f"{full} is a {v.variability} {v.causality}: only parameters and "
                                             "inputs take values")
            tel = [t for t in p if _local(t) in SSP_TYPE.values()]
            if not tel:
                raise rd.err(pkey, "has no value element (Real, Integer, Boolean)")
            t = _local(tel[0])
            if t not in ("Real", "Integer", "Boolean"):
                raise rd.err(f"{pkey}/{t}", f"unsupported parameter type {t}")
            if t != v.type:
                raise rd.err(f"{pkey}/{t}", f"type mismatch: the value is {t}, {full} is {v.type}")
            try:
                out.append((full, parse_value(tel[0].get("value"), t)))
            except ValueError as exc:
                raise rd.err(f"{pkey}/{t}@value", str(exc)) from None
    return out


def qualified_parameters(sc: Scenario) -> dict[str, float]:
    """Every start value of a scenario as ``instance.variable`` -> value (what fmpy's ``simulate_ssp`` takes
    as its ``parameter_set``; it applies no binding of the archive itself)."""
    return {f"{i}.{k}": v for i, f in sc.fmus.items() for k, v in f.parameters.items()}

