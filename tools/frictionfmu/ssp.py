"""Export a scenario as an SSP 1.0 archive (System Structure and Parameterization) for other tools.

The archive holds::

    SystemStructure.ssd        the system: one Component per FMU instance, its Connections, and
                               system-level Connectors for every recorded output (``<instance>_<variable>``)
                               and every input a scenario [[signals]] table drives
    resources/<Name>.fmu       the FMUs (one file per FMU; instances of one FMU share it)
    resources/<scenario>.ssv   the scenario's start values, bound to the system by a ParameterBinding
                               (names ``instance.variable``, typed Real, Integer or Boolean as the FMU says)

The SSD's DefaultExperiment gives start and stop time; SSP 1.0 has no place for the communication step,
so it is stored (with the [[signals]] time tables, which SSP cannot express) in a vendor annotation of
type ``org.frictionfmu.scenario``. Importers drive the system inputs themselves.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from .fmu import fmu_path
from .scenario import Scenario, ScenarioError

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
FX_NS = "https://frictionfmu.invalid/ssp-annotation"  # names the annotation's vocabulary, not a location
_TYPES = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer", "Boolean": "Boolean"}


@dataclass
class SspExport:
    """Where the archive went and what could not be expressed in it."""

    path: Path
    components: dict[str, str]  # instance -> resources/<file>.fmu
    outputs: list[str]  # system-level output connectors
    inputs: list[str]  # system-level input connectors (signals)
    notes: list[str] = field(default_factory=list)


def connector_name(ref: str) -> str:
    """System-level connector for ``instance.variable``: ``instance_variable``."""
    return ref.replace(".", "_")


def _fmt(v: float, t: str) -> str:
    if t == "Integer":
        return str(int(v))
    if t == "Boolean":
        return "true" if v else "false"
    return repr(float(v))


def export_ssp(sc: Scenario, out: Path, fmi_version: int | None = None) -> SspExport:
    """Write ``sc`` as an SSP 1.0 archive at ``out`` (a ``.ssp`` file); the FMUs must be built."""
    from fmpy import read_model_description

    v = int(fmi_version or sc.fmi_version)
    mds = {}
    files: dict[str, Path] = {}
    resources: dict[str, str] = {}
    for inst, spec in sc.fmus.items():
        p = fmu_path(spec.fmu, v)
        if not p.exists():
            raise ScenarioError(sc.file, f"fmus.{inst}.fmu",
                                f"{p} does not exist (build ours with 'make fmus')")
        mds[inst] = read_model_description(str(p))
        if str(p) not in files.values():
            name = p.name
            k = 2
            while name in files:
                name = f"{p.stem}_{k}.fmu"
                k += 1
            files[name] = p
        resources[inst] = "resources/" + next(n for n, q in files.items() if q == p)
    types = {inst: {mv.name: _TYPES.get(mv.type, "") for mv in md.modelVariables} for inst, md in mds.items()}
    causality = {inst: {mv.name: mv.causality for mv in md.modelVariables} for inst, md in mds.items()}
    notes: list[str] = []

    def typ(ref: str, key: str) -> str:
        inst, var = ref.split(".")
        if var not in types[inst]:
            raise ScenarioError(sc.file, key, f"{sc.fmus[inst].fmu} ({inst}) has no variable {var!r}")
        t = types[inst][var]
        if not t:
            raise ScenarioError(sc.file, key, f"{ref}: type not expressible as an SSP 1.0 connector")
        return t

    # connectors of each component: every connected/driven input, every connection source and recorded output
    comp_conn: dict[str, dict[str, tuple[str, str]]] = {i: {} for i in sc.fmus}
    for i, c in enumerate(sc.connections):
        ends = ((c.src, "output", f"connections[{i}].from"), (c.dst, "input", f"connections[{i}].to"))
        for ref, kind, key in ends:
            inst, var = ref.split(".")
            comp_conn[inst][var] = (kind, typ(ref, key))
    inputs: list[tuple[str, str, str]] = []  # (system connector, ref, type)
    for i, sg in enumerate(sc.signals):
        inst, var = sg.dst.split(".")
        t = typ(sg.dst, f"signals[{i}].to")
        comp_conn[inst][var] = ("input", t)
        inputs.append((connector_name(sg.dst), sg.dst, t))
    recorded = list(sc.record) or [f"{i}.{n}" for i, c in causality.items() for n, k in c.items()
                                   if k == "output" and types[i][n] == "Real"]
    outputs: list[tuple[str, str, str]] = []
    for j, ref in enumerate(recorded):
        inst, var = ref.split(".")
        t = typ(ref, f"record.variables[{j}]")
        if causality[inst][var] != "output":
            notes.append(f"{ref} is recorded but is not an output ({causality[inst][var]}): no connector")
            continue
        comp_conn[inst][var] = ("output", t)
        outputs.append((connector_name(ref), ref, t))
    names = [n for n, _, _ in inputs + outputs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ScenarioError(sc.file, "record", f"system connector names collide: {', '.join(dup)}")

    ssd = _ssd(sc, resources, comp_conn, inputs, outputs)
    ssv = _ssv(sc, types)
    if sc.signals:
        notes.append("the [[signals]] tables drive system inputs " + ", ".join(n for n, _, _ in inputs)
                     + "; SSP 1.0 cannot hold time tables: they are in the org.frictionfmu.scenario "
                     "annotation")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.writestr(f"resources/{sc.name}.ssv", ssv)
        for name, p in files.items():
            z.write(p, f"resources/{name}")
    return SspExport(out, resources, [n for n, _, _ in outputs], [n for n, _, _ in inputs], notes)


def _connector(name: str, kind: str, t: str, indent: str) -> str:
    return f'{indent}<ssd:Connector name={quoteattr(name)} kind="{kind}"><ssc:{t}/></ssd:Connector>\n'


def _ssd(sc: Scenario, resources: dict[str, str], comp_conn: dict[str, dict[str, tuple[str, str]]],
         inputs: list[tuple[str, str, str]], outputs: list[tuple[str, str, str]]) -> str:
    x = ['<?xml version="1.0" encoding="UTF-8"?>\n',
         f'<ssd:SystemStructureDescription xmlns:ssd="{NS["ssd"]}" xmlns:ssc="{NS["ssc"]}" '
         f'version="1.0" name={quoteattr(sc.name)} generationTool="frictionfmu">\n',
         f'  <ssd:System name={quoteattr(sc.name)} description={quoteattr(sc.description)}>\n']
    if inputs or outputs:
        x.append("    <ssd:Connectors>\n")
        x += [_connector(n, "input", t, "      ") for n, _, t in inputs]
        x += [_connector(n, "output", t, "      ") for n, _, t in outputs]
        x.append("    </ssd:Connectors>\n")
    x.append("    <ssd:ParameterBindings>\n"
             f'      <ssd:ParameterBinding source="resources/{escape(sc.name)}.ssv"/>\n'
             "    </ssd:ParameterBindings>\n")
    x.append("    <ssd:Elements>\n")
    for inst, src in resources.items():
        x.append(f'      <ssd:Component name={quoteattr(inst)} source={quoteattr(src)} '
                 'type="application/x-fmu-sharedlibrary">\n')
        if comp_conn[inst]:
            x.append("        <ssd:Connectors>\n")
            for var, (kind, t) in comp_conn[inst].items():
                x.append(_connector(var, kind, t, "          "))
            x.append("        </ssd:Connectors>\n")
        x.append("      </ssd:Component>\n")
    x.append("    </ssd:Elements>\n")
    conns = []
    for c in sc.connections:
        (si, sv), (di, dv) = c.src.split("."), c.dst.split(".")
        conns.append(f'startElement={quoteattr(si)} startConnector={quoteattr(sv)} '
                     f'endElement={quoteattr(di)} endConnector={quoteattr(dv)}')
    for n, ref, _ in inputs:
        di, dv = ref.split(".")
        conns.append(f'startConnector={quoteattr(n)} endElement={quoteattr(di)} endConnector={quoteattr(dv)}')
    for n, ref, _ in outputs:
        si, sv = ref.split(".")
        conns.append(f'startElement={quoteattr(si)} startConnector={quoteattr(sv)} '
                     f'endConnector={quoteattr(n)}')
    if conns:
        x.append("    <ssd:Connections>\n")
        x += [f"      <ssd:Connection {c}/>\n" for c in conns]
        x.append("    </ssd:Connections>\n")
    x.append("  </ssd:System>\n")
    x.append(f'  <ssd:DefaultExperiment startTime="{sc.start!r}" stopTime="{sc.stop!r}">\n'
             "    <ssd:Annotations>\n"
             '      <ssc:Annotation type="org.frictionfmu.scenario">\n'
             f'        <fx:Scenario xmlns:fx="{FX_NS}" stepSize="{sc.step!r}" '
             f'fmiVersion="{sc.fmi_version}">\n')
    for sg in sc.signals:
        x.append(f'          <fx:Signal to={quoteattr(sg.dst)} times="{" ".join(map(repr, sg.times))}" '
                 f'values="{" ".join(map(repr, sg.values))}"/>\n')
    x.append("        </fx:Scenario>\n      </ssc:Annotation>\n    </ssd:Annotations>\n"
             "  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n")
    return "".join(x)


def _ssv(sc: Scenario, types: dict[str, dict[str, str]]) -> str:
    x = ['<?xml version="1.0" encoding="UTF-8"?>\n',
         f'<ssv:ParameterSet xmlns:ssv="{NS["ssv"]}" version="1.0" name={quoteattr(sc.name)}>\n',
         "  <ssv:Parameters>\n"]
    for inst, spec in sc.fmus.items():
        for var, val in spec.parameters.items():
            t = types[inst].get(var) or "Real"
            x.append(f'    <ssv:Parameter name={quoteattr(inst + "." + var)}>'
                     f'<ssv:{t} value="{_fmt(val, t)}"/></ssv:Parameter>\n')
    x.append("  </ssv:Parameters>\n</ssv:ParameterSet>\n")
    return "".join(x)
