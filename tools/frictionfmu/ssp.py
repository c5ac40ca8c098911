"""Export a scenario as an SSP 1.0 archive (System Structure and Parameterization) that SSP engines load as
it is, with every parameter applied.

The archive holds::

    SystemStructure.ssd         one Component per FMU instance, its Connectors, its ParameterBinding, and
                                the Connections between components
    resources/<Name>.fmu        the FMUs, one file per FMU (instances of one FMU share it)
    resources/<instance>.ssv    each instance's start values, names relative to the component

Where the engines look (checked against libcosim 0.0.6 (libcosimpy) and fmpy 0.3.32):

- **Parameters.** ``bindings="component"`` (default): a ParameterBinding inside each Component whose
  ``source`` is that instance's ``.ssv`` (bare names ``m``, ``b``): libcosim applies these (it reads only
  Component-level bindings, and only the first one of each component; names are relative). With
  ``bindings="system"`` the same files are bound at the System with the standard's ``prefix="<instance>."``
  (every name is then read as ``instance.name``): standard SSP, but libcosim ignores System bindings.
  fmpy's ``simulate_ssp`` applies no binding at all: it takes one ``parameter_set`` argument with names
  ``instance.variable`` (:func:`frictionfmu.ssp_import.qualified_parameters` builds it from the archive).
- **Step, start, stop.** The SSD's ``DefaultExperiment`` has ``startTime`` and ``stopTime`` (libcosim reads
  startTime; stopTime it leaves to the caller's ``simulate_until``). The step is in the annotation
  ``com.opensimulationplatform`` (``osp:Algorithm/osp:FixedStepAlgorithm baseStepSize``), which is where
  libcosim's ``from_ssp_file(path)`` (no step argument) takes its algorithm from; fmpy reads none of these
  (start, stop and step are arguments of ``simulate_ssp``).
- **Connections** join component connectors only. SSP allows connections to System connectors with one
  end open, but libcosim requires ``startElement`` and ``endElement`` on every Connection, so System
  connectors (recorded outputs, inputs a [[signals]] table drives) are written only with
  ``system_connectors=True`` (fmpy accepts those).
- **What SSP 1.0 cannot say** is in our annotation ``org.frictionfmu.scenario`` on the DefaultExperiment:
  the step size, the FMI version, the coupling the scenario was made for (``gauss-seidel``: the order our
  master visits the components in), the connections that need that order (into a direct-feedthrough
  input: a Jacobi engine such as libcosim or fmpy gives them the source's value one step late), the
  recorded variables, the [[checks]] and the [[signals]] time tables (an [analysis] study stays in the
  scenario file).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from lxml import etree  # fmpy's dependency

from .fmu import FmuNotBuiltError, fmu_path, outputs_with_feedthrough
from .scenario import Scenario, ScenarioError
from .ssp_format import (
    FMU_MIME,
    FX_NS,
    FX_TYPE,
    NS,
    OSP_NS,
    OSP_TYPE,
    SSD_NAME,
    SSP_TYPE,
    SSV_MIME,
    format_value,
    schema_errors,
)

BINDINGS = ("component", "system")


@dataclass
class SspExport:
    """Where the archive went, what it holds, and what an engine must be told."""

    path: Path
    components: dict[str, str]  # instance -> resources/<file>.fmu
    parameters: dict[str, dict[str, str]]  # instance -> {variable: value text as written}
    outputs: list[str]  # system-level output connectors (system_connectors=True only)
    inputs: list[str]  # system-level input connectors (system_connectors=True only)
    gauss_seidel: list[str]  # connections "a.y -> b.u" into a direct-feedthrough input
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def connector_name(ref: str) -> str:
    """System-level connector for ``instance.variable``: ``instance_variable``."""
    return ref.replace(".", "_")


class _Model:
    """What the export needs to know of one FMU: types, causalities, feedthrough."""

    def __init__(self, path: Path) -> None:
        md = read_model_description(str(path))
        self.path = path
        self.fmi_version = int(md.fmiVersion.split(".")[0])
        self.types = {v.name: SSP_TYPE.get(v.type, "") for v in md.modelVariables}
        self.causality = {v.name: v.causality for v in md.modelVariables}
        self.feedthrough = outputs_with_feedthrough(md)

    def feeds_through(self, var: str) -> list[str]:
        return sorted(o for o, ins in self.feedthrough.items() if var in ins)


def export_ssp(sc: Scenario, out: Path, fmi_version: int | None = None, bindings: str = "component",
               system_connectors: bool = False) -> SspExport:
    """Write ``sc`` as an SSP 1.0 archive at ``out`` (a ``.ssp`` file); the FMUs must be built.

    ``bindings``: ``"component"`` (a binding in each Component, relative names: what libcosim reads) or
    ``"system"`` (the per-instance files bound at the System with ``prefix="<instance>."``).
    ``system_connectors``: also write System connectors for the recorded outputs and the signal-driven
    inputs, connected with one open end (fmpy accepts them; libcosim refuses such an SSD).
    """
    if bindings not in BINDINGS:
        raise ValueError(f"bindings = {bindings!r}: must be one of {', '.join(BINDINGS)}")
    v = int(fmi_version or sc.fmi_version)
    models: dict[str, _Model] = {}
    files: dict[Path, str] = {}  # FMU file -> resources/<name>
    resources: dict[str, str] = {}
    by_path: dict[Path, _Model] = {}
    for inst, spec in sc.fmus.items():
        p = fmu_path(spec.fmu, v).resolve()
        if not p.exists():
            raise FmuNotBuiltError(p, sc.file, f"fmus.{inst}.fmu")
        if p not in by_path:
            by_path[p] = _Model(p)
            name = p.name
            taken = set(files.values())
            k = 2
            while f"resources/{name}" in taken:  # two different FMUs of the same file name
                name = f"{p.stem}_{k}{p.suffix}"
                k += 1
            files[p] = f"resources/{name}"
        models[inst] = by_path[p]
        resources[inst] = files[p]
    versions = {m.fmi_version for m in models.values()}
    if len(versions) != 1:
        raise ScenarioError(sc.file, "fmus", f"the FMUs mix FMI versions {sorted(versions)}; an SSP "
                                             "annotation states one")
    (fmi,) = versions

    def typ(ref: str, key: str) -> str:
        inst, var = ref.split(".")
        m = models[inst]
        if var not in m.types:
            raise ScenarioError(sc.file, key, f"{sc.fmus[inst].fmu} ({inst}) has no variable {var!r}")
        if m.types[var] not in ("Real", "Integer", "Boolean"):
            raise ScenarioError(sc.file, key, f"{ref}: type {m.types[var] or 'unknown'} is not one an SSP "
                                              "1.0 connector of a scenario can carry (Real, Integer, Boolean)")
        return m.types[var]

    # component connectors: connected ends, signal-driven inputs, recorded outputs
    comp_conn: dict[str, dict[str, tuple[str, str]]] = {i: {} for i in sc.fmus}
    gauss_seidel: list[str] = []
    for i, c in enumerate(sc.connections):
        for ref, kind, key in ((c.src, "output", f"connections[{i}].from"), (c.dst, "input", f"connections[{i}].to")):
            inst, var = ref.split(".")
            comp_conn[inst][var] = (kind, typ(ref, key))
        di, dv = c.dst.split(".")
        outs = models[di].feeds_through(dv)
        if outs:
            gauss_seidel.append(f"{c.src} -> {c.dst}")
    sys_inputs: list[tuple[str, str, str]] = []
    for i, sg in enumerate(sc.signals):
        inst, var = sg.dst.split(".")
        t = typ(sg.dst, f"signals[{i}].to")
        comp_conn[inst][var] = ("input", t)
        sys_inputs.append((connector_name(sg.dst), sg.dst, t))
    recorded = list(sc.record) or [f"{i}.{n}" for i, m in models.items() for n, k in m.causality.items()
                                   if k == "output" and m.types[n] == "Real"]
    notes: list[str] = []
    sys_outputs: list[tuple[str, str, str]] = []
    for j, ref in enumerate(recorded):
        inst, var = ref.split(".")
        t = typ(ref, f"record.variables[{j}]")
        k = models[inst].causality[var]
        if k != "output":
            notes.append(f"{ref} is recorded but is a {k}, not an output: no connector (engines record "
                         "connectors)")
            continue
        comp_conn[inst][var] = ("output", t)
        sys_outputs.append((connector_name(ref), ref, t))
    if system_connectors:
        names = [n for n, _, _ in sys_inputs + sys_outputs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ScenarioError(sc.file, "record", f"system connector names collide: {', '.join(dup)}")
    else:
        sys_inputs, sys_outputs = [], []

    params: dict[str, dict[str, tuple[str, str]]] = {}
    for inst, spec in sc.fmus.items():
        params[inst] = {}
        for var, val in spec.parameters.items():
            key = f"fmus.{inst}.parameters.{var}"
            t = typ(f"{inst}.{var}", key)
            if models[inst].causality[var] not in ("parameter", "input"):
                raise ScenarioError(sc.file, key, f"{inst}.{var} is a {models[inst].causality[var]}: SSP "
                                                  "engines set only parameters and inputs")
            params[inst][var] = (t, format_value(val, t))

    warnings: list[str] = []
    if gauss_seidel:
        warnings.append("these connections feed a direct-feedthrough input (an output of the receiving FMU "
                        "depends on it at once), so the scenario's results need Gauss-Seidel order, source first, "
                        "as our master runs them; a Jacobi engine (libcosim, fmpy's simulate_ssp) passes that "
                        "output on one communication step late and its results differ: "
                        + "; ".join(gauss_seidel) + " (listed in the SSD's org.frictionfmu.scenario annotation; "
                        "'frictionfmu export-fmu' writes the loop as one FMU that a Jacobi engine runs exactly)")
    if fmi != 2:
        notes.append(f"the FMUs are FMI {fmi}: libcosim 0.0.6 and fmpy's simulate_ssp run FMI 2.0 FMUs only "
                     "(frictionfmu run FILE.ssp runs both versions)")
    if sc.signals:
        notes.append("the [[signals]] tables drive inputs " + ", ".join(s.dst for s in sc.signals)
                     + "; SSP 1.0 cannot hold time tables: they are in the org.frictionfmu.scenario annotation"
                     + ("" if system_connectors else " (give system_connectors to expose them as System inputs)"))
    if bindings == "system":
        notes.append("parameters are bound at the System with prefix '<instance>.': libcosim reads only "
                     "Component-level bindings and will run the FMUs on their defaults")

    ssd = _ssd(sc, fmi, resources, comp_conn, sys_inputs, sys_outputs, bindings, gauss_seidel, recorded)
    ssvs = {inst: _ssv(f"{sc.name}.{inst}", p) for inst, p in params.items() if p}
    for doc, kind, what in [(ssd, "ssd", SSD_NAME), *[(x, "ssv", f"resources/{i}.ssv") for i, x in ssvs.items()]]:
        errs = schema_errors(doc, kind)
        if errs:  # a bug of ours, never the user's input
            raise RuntimeError(f"{what} does not validate against the SSP 1.0 schema: {'; '.join(errs[:5])}")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD_NAME, ssd)
        for inst, doc in ssvs.items():
            z.writestr(f"resources/{inst}.ssv", doc)
        for p, name in files.items():
            z.write(p, name)
    return SspExport(out, resources, {i: {k: s for k, (_, s) in p.items()} for i, p in params.items()},
                     [n for n, _, _ in sys_outputs], [n for n, _, _ in sys_inputs], gauss_seidel, notes, warnings)


def _el(parent: Any, ns: str, tag: str, **attrs: str) -> Any:
    e = etree.SubElement(parent, f"{{{NS[ns]}}}{tag}")
    for k, val in attrs.items():
        e.set(k, val)
    return e


def _connectors(parent: Any, items: list[tuple[str, str, str]]) -> None:
    if not items:
        return
    cs = _el(parent, "ssd", "Connectors")
    for name, kind, t in items:
        _el(_el(cs, "ssd", "Connector", name=name, kind=kind), "ssc", t)


def _ssd(sc: Scenario, fmi: int, resources: dict[str, str], comp_conn: dict[str, dict[str, tuple[str, str]]],
         sys_inputs: list[tuple[str, str, str]], sys_outputs: list[tuple[str, str, str]], bindings: str,
         gauss_seidel: list[str], recorded: list[str]) -> bytes:
    nsmap = {"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"], "osp": OSP_NS, "fx": FX_NS}
    root = etree.Element(f"{{{NS['ssd']}}}SystemStructureDescription", nsmap=nsmap)
    root.set("version", "1.0")
    root.set("name", sc.name)
    root.set("generationTool", "frictionfmu")
    system = _el(root, "ssd", "System", name=sc.name)
    if sc.description:
        system.set("description", sc.description)
    _connectors(system, [(n, "input", t) for n, _, t in sys_inputs] + [(n, "output", t) for n, _, t in sys_outputs])
    with_params = [i for i in sc.fmus if sc.fmus[i].parameters]
    if bindings == "system" and with_params:
        pbs = _el(system, "ssd", "ParameterBindings")
        for inst in with_params:
            _el(pbs, "ssd", "ParameterBinding", type=SSV_MIME, source=f"resources/{inst}.ssv", prefix=f"{inst}.")
    elements = _el(system, "ssd", "Elements")
    for inst, src in resources.items():
        comp = _el(elements, "ssd", "Component", name=inst, type=FMU_MIME, source=src)
        _connectors(comp, [(var, kind, t) for var, (kind, t) in comp_conn[inst].items()])
        if bindings == "component" and inst in with_params:
            _el(_el(comp, "ssd", "ParameterBindings"), "ssd", "ParameterBinding", type=SSV_MIME,
                source=f"resources/{inst}.ssv")
    conns = []
    for c in sc.connections:
        (si, sv), (di, dv) = c.src.split("."), c.dst.split(".")
        conns.append({"startElement": si, "startConnector": sv, "endElement": di, "endConnector": dv})
    for n, ref, _ in sys_inputs:
        di, dv = ref.split(".")
        conns.append({"startConnector": n, "endElement": di, "endConnector": dv})
    for n, ref, _ in sys_outputs:
        si, sv = ref.split(".")
        conns.append({"startElement": si, "startConnector": sv, "endConnector": n})
    if conns:
        cs = _el(system, "ssd", "Connections")
        for a in conns:
            _el(cs, "ssd", "Connection", **a)
    de = _el(root, "ssd", "DefaultExperiment", startTime=repr(sc.start), stopTime=repr(sc.stop))
    anns = _el(de, "ssd", "Annotations")
    osp = _el(anns, "ssc", "Annotation", type=OSP_TYPE)
    alg = etree.SubElement(etree.SubElement(osp, f"{{{OSP_NS}}}Algorithm"), f"{{{OSP_NS}}}FixedStepAlgorithm")
    alg.set("baseStepSize", repr(sc.step))
    fx = etree.SubElement(_el(anns, "ssc", "Annotation", type=FX_TYPE), f"{{{FX_NS}}}Scenario")
    fx.set("stepSize", repr(sc.step))
    fx.set("fmiVersion", str(fmi))
    fx.set("coupling", "gauss-seidel")
    fx.set("record", " ".join(recorded))
    for g in gauss_seidel:
        src, dst = g.split(" -> ")
        e = etree.SubElement(fx, f"{{{FX_NS}}}NeedsGaussSeidel")
        e.set("from", src)
        e.set("to", dst)
    for ck in sc.checks:
        e = etree.SubElement(fx, f"{{{FX_NS}}}Check")
        e.set("name", ck.name)
        e.set("kind", ck.kind)
        e.set("variable", ck.variable)
        e.set("options", json.dumps(ck.options, sort_keys=True))
    for sg in sc.signals:
        e = etree.SubElement(fx, f"{{{FX_NS}}}Signal")
        e.set("to", sg.dst)
        e.set("times", " ".join(map(repr, sg.times)))
        e.set("values", " ".join(map(repr, sg.values)))
        e.set("interpolation", sg.interpolation)
        if sg.rate_to:
            e.set("rate_to", sg.rate_to)
    return bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))


def _ssv(name: str, params: dict[str, tuple[str, str]]) -> bytes:
    root = etree.Element(f"{{{NS['ssv']}}}ParameterSet", nsmap={"ssv": NS["ssv"]})
    root.set("version", "1.0")
    root.set("name", name)
    ps = etree.SubElement(root, f"{{{NS['ssv']}}}Parameters")
    for var, (t, text) in params.items():
        p = etree.SubElement(ps, f"{{{NS['ssv']}}}Parameter")
        p.set("name", var)
        etree.SubElement(p, f"{{{NS['ssv']}}}{t}").set("value", text)
    return bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))
