"""Generate an FMU's interface files from its single source of truth, ``fmus/<Name>/model.toml``.

Outputs (into ``--out DIR``):

- ``fmi2/modelDescription.xml`` and ``fmi3/modelDescription.xml`` (FMI 2.0 and 3.0 co-simulation),
- ``fmi3/buildDescription.xml`` (how an importer compiles ``sources/``),
- ``model_vars.h``: the C variable table (value references, types, causality, variability, start, range),
- ``sources.txt``: the C sources of the FMU relative to the repository root, one per line,
- ``documentation/index.html``: what the model is, its equations and every variable with its unit.

Only the standard library is used, so CMake can run this before any virtual environment exists.
"""

from __future__ import annotations

import argparse
import html
import math
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from docspec import PlotSpec, load_plot

CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
TYPES = {"Real": ("Real", "Float64", "VT_REAL"), "Integer": ("Integer", "Int32", "VT_INTEGER"),
         "Boolean": ("Boolean", "Boolean", "VT_BOOLEAN")}

# Every unit the FMUs may declare: the quantity it measures (also the name of its type definition, which the
# variables reference with declaredType, as strict importers expect) and its SI base-unit exponents (kg, m, s, rad).
UNITS: dict[str, tuple[str, dict[str, int]]] = {
    "1": ("Dimensionless", {}),
    "s": ("Time", {"s": 1}),
    "1/s": ("Frequency", {"s": -1}),
    "kg": ("Mass", {"kg": 1}),
    "kg.m2": ("MomentOfInertia", {"kg": 1, "m": 2}),
    "m": ("Length", {"m": 1}),
    "m/s": ("Velocity", {"m": 1, "s": -1}),
    "m/s2": ("Acceleration", {"m": 1, "s": -2}),
    "rad": ("Angle", {"rad": 1}),
    "rad/s": ("AngularVelocity", {"rad": 1, "s": -1}),
    "rad/s2": ("AngularAcceleration", {"rad": 1, "s": -2}),
    "N": ("Force", {"kg": 1, "m": 1, "s": -2}),
    "N/s": ("ForceRate", {"kg": 1, "m": 1, "s": -3}),
    "N/m": ("TranslationalSpringConstant", {"kg": 1, "s": -2}),
    "N.s/m": ("TranslationalDampingConstant", {"kg": 1, "s": -1}),
    "N.m": ("Torque", {"kg": 1, "m": 2, "s": -2}),
    "N.m/s": ("TorqueRate", {"kg": 1, "m": 2, "s": -3}),
    "N.m/rad": ("RotationalSpringConstant", {"kg": 1, "m": 2, "s": -2, "rad": -1}),
    "N.m.s/rad": ("RotationalDampingConstant", {"kg": 1, "m": 2, "s": -1, "rad": -1}),
    "J": ("Energy", {"kg": 1, "m": 2, "s": -2}),
}
assert len({q for q, _ in UNITS.values()}) == len(UNITS), "one type definition per unit"

LOG_CATEGORIES = (
    ("logEvents", "Stick/slip events, switch instants and designs"),
    ("logStatusWarning", "Warnings"),
    ("logStatusError", "Errors: invalid calls and values"),
    ("logCalls", "Every FMI function call"),
)


class SpecError(ValueError):
    """An error in a model.toml file, naming the file and the key."""


@dataclass
class Variable:
    name: str
    vr: int
    type: str
    causality: str
    variability: str
    start: float
    unit: str
    description: str
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    max_exclusive: bool = False
    rate_of: str | None = None
    depends_on: list[str] = field(default_factory=list)

    @property
    def initial(self) -> str | None:
        """FMI ``initial`` attribute: exact for parameters and inputs, calculated for outputs."""
        if self.causality in ("parameter", "input"):
            return None  # default (exact) is implied
        if self.causality == "output" or self.causality == "calculatedParameter":
            return "calculated"
        return "exact" if self.variability == "constant" else "calculated"

    @property
    def has_start(self) -> bool:
        return self.initial in (None, "exact")


@dataclass
class Model:
    name: str
    description: str
    token: str
    sources: list[str]
    variables: list[Variable]
    doc_html: str
    start: float
    stop: float
    step: float
    uses_input_derivatives: bool
    plot: PlotSpec  # the documentation plot ([documentation_plot], docspec.py)
    glue: str  # the model's glue source, e.g. fmus/<Name>/model.c, relative to the repository root


def _fmt(x: float, type_: str = "Real") -> str:
    if type_ == "Boolean":
        return "true" if x else "false"
    if type_ == "Integer":
        return str(int(x))
    return repr(float(x))


def load(path: Path) -> Model:
    """Read and check ``model.toml``; raise :class:`SpecError` naming the file and the key."""
    data = tomllib.loads(path.read_text())
    where = str(path)
    try:
        m = data["model"]
        name = m["name"]
        exp = data.get("default_experiment", {})
    except KeyError as exc:
        raise SpecError(f"{where}: missing key {exc}") from None
    if not name.isidentifier():
        raise SpecError(f"{where}: model.name {name!r} must be a C identifier")
    variables: list[Variable] = []
    seen: set[str] = set()
    for i, v in enumerate(data.get("variable", [])):
        key = f"variable[{i}]"
        allowed = {"name", "causality", "variability", "type", "start", "unit", "description", "min", "max",
                   "min_exclusive", "max_exclusive", "rate_of", "depends_on"}
        unknown = set(v) - allowed
        if unknown:
            raise SpecError(f"{where}: {key} has unknown keys {sorted(unknown)}")
        vname = v.get("name", "")
        if not vname.isidentifier() or vname in seen:
            raise SpecError(f"{where}: {key}.name {vname!r} must be a unique C identifier")
        seen.add(vname)
        causality = v.get("causality", "local")
        variability = v.get("variability", "continuous" if v.get("type", "Real") == "Real" else "discrete")
        type_ = v.get("type", "Real")
        unit = v.get("unit", "1" if type_ == "Real" else "")
        if causality not in CAUSALITIES:
            raise SpecError(f"{where}: {key}.causality {causality!r} must be one of {CAUSALITIES}")
        if variability not in VARIABILITIES:
            raise SpecError(f"{where}: {key}.variability {variability!r} must be one of {VARIABILITIES}")
        if type_ not in TYPES:
            raise SpecError(f"{where}: {key}.type {type_!r} must be one of {tuple(TYPES)}")
        if type_ == "Real" and unit not in UNITS:
            raise SpecError(f"{where}: {key}.unit {unit!r} is not declared in fmugen.UNITS")
        if "description" not in v:
            raise SpecError(f"{where}: {key} ({vname}) needs a description")
        start = float(v.get("start", 0.0))
        if not math.isfinite(start):
            raise SpecError(f"{where}: {key}.start must be finite")
        variables.append(Variable(
            name=vname, vr=i + 1, type=type_, causality=causality, variability=variability, start=start,
            unit=unit, description=v["description"], min=v.get("min"), max=v.get("max"),
            min_exclusive=bool(v.get("min_exclusive", False)), max_exclusive=bool(v.get("max_exclusive", False)),
            rate_of=v.get("rate_of"), depends_on=list(v.get("depends_on", []))))
    names = {v.name: v for v in variables}
    for v in variables:
        if v.rate_of is not None and (v.rate_of not in names or names[v.rate_of].causality != "input"
                                      or v.causality != "input"):
            raise SpecError(f"{where}: {v.name}.rate_of must name another input")
        for dep in v.depends_on:
            if dep not in names or names[dep].causality != "input":
                raise SpecError(f"{where}: {v.name}.depends_on entry {dep!r} is not an input")
    doc_file = path.parent / m.get("doc", "doc.html")
    start, stop = float(exp.get("start", 0.0)), float(exp.get("stop", 1.0))
    try:
        plot = load_plot(where, data, {v.name: v.causality for v in variables},
                         {v.rate_of: v.name for v in variables if v.rate_of}, start, stop)
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    return Model(
        name=name, description=m.get("description", ""), token=m["token"], sources=list(m["sources"]),
        variables=variables, doc_html=doc_file.read_text() if doc_file.exists() else "",
        start=start, stop=stop, step=float(exp.get("step", 1e-3)),
        uses_input_derivatives=any(v.rate_of for v in variables), plot=plot,
        glue=str((path.parent / "model.c").resolve().relative_to(Path(__file__).resolve().parents[2])))


def _used_units(model: Model) -> list[str]:
    return sorted({"s"} | {v.unit for v in model.variables if v.type == "Real"})


def _units_xml(model: Model, indent: str) -> str:
    out = [f"{indent}<UnitDefinitions>"]
    for u in _used_units(model):
        attrs = "".join(f' {k}="{e}"' for k, e in UNITS[u][1].items())
        out.append(f'{indent}  <Unit name="{u}"><BaseUnit{attrs}/></Unit>')
    out.append(f"{indent}</UnitDefinitions>")
    return "\n".join(out)


def _types_xml(model: Model, version: int, indent: str) -> str:
    """One real type per unit (quantity and unit on the type; variables refer to it with declaredType)."""
    out = [f"{indent}<TypeDefinitions>"]
    for u in _used_units(model):
        q = UNITS[u][0]
        if version == 2:
            out.append(f'{indent}  <SimpleType name="{q}"><Real quantity="{q}" unit="{u}"/></SimpleType>')
        else:
            out.append(f'{indent}  <Float64Type name="{q}" quantity="{q}" unit="{u}"/>')
    out.append(f"{indent}</TypeDefinitions>")
    return "\n".join(out)


def _declared_type(v: Variable) -> str:
    return f' declaredType="{UNITS[v.unit][0]}"' if v.type == "Real" else ""


def _range_attrs(v: Variable) -> str:
    s = ""
    if v.type != "Boolean":
        if v.min is not None:
            s += f' min="{_fmt(v.min, v.type)}"'
        if v.max is not None:
            s += f' max="{_fmt(v.max, v.type)}"'
    return s


def _log_categories_xml(indent: str) -> str:
    rows = [f'{indent}  <Category name="{n}" description="{html.escape(d)}"/>' for n, d in LOG_CATEGORIES]
    return f"{indent}<LogCategories>\n" + "\n".join(rows) + f"\n{indent}</LogCategories>"


FMI_SOURCES = {2: ["src_c/fmi/fmu_instance.c", "src_c/fmi/fmi2_adapter.c"],
               3: ["src_c/fmi/fmu_instance.c", "src_c/fmi/fmi3_adapter.c"]}


def all_sources(model: Model, version: int) -> list[str]:
    """Every C source of the FMU for one FMI version, relative to the repository root."""
    return [*model.sources, model.glue, *FMI_SOURCES[version]]


def _source_names(model: Model, version: int) -> list[str]:
    return [Path(s).name for s in all_sources(model, version)]


def fmi2_xml(model: Model) -> str:
    idx = {v.name: i + 2 for i, v in enumerate(model.variables)}  # index 1 is time
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName="{model.name}" guid="{model.token}"',
           f'  description="{html.escape(model.description)}" generationTool="frictionfmu fmugen"',
           '  variableNamingConvention="flat" numberOfEventIndicators="0">',
           f'  <CoSimulation modelIdentifier="{model.name}" canHandleVariableCommunicationStepSize="true"',
           f'    canInterpolateInputs="{"true" if model.uses_input_derivatives else "false"}"'
           ' maxOutputDerivativeOrder="0"',
           '    canGetAndSetFMUstate="true" canSerializeFMUstate="true">',
           "    <SourceFiles>"]
    out += [f'      <File name="{n}"/>' for n in _source_names(model, 2)]
    out += ["    </SourceFiles>", "  </CoSimulation>", _units_xml(model, "  "), _types_xml(model, 2, "  "),
            _log_categories_xml("  "),
            f'  <DefaultExperiment startTime="{model.start!r}" stopTime="{model.stop!r}" stepSize="{model.step!r}"/>',
            "  <ModelVariables>",
            '    <!-- index 1 -->',
            '    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"'
            ' description="simulation time">',
            f'      <Real declaredType="{UNITS["s"][0]}"/>',
            "    </ScalarVariable>"]
    for i, v in enumerate(model.variables):
        init = f' initial="{v.initial}"' if v.initial else ""
        out.append(f'    <!-- index {i + 2} -->')
        out.append(f'    <ScalarVariable name="{v.name}" valueReference="{v.vr}" causality="{v.causality}"'
                   f' variability="{v.variability}"{init} description="{html.escape(v.description)}">')
        attrs = _declared_type(v) + (f' start="{_fmt(v.start, v.type)}"' if v.has_start else "")
        attrs += _range_attrs(v)
        out.append(f"      <{v.type}{attrs}/>")
        out.append("    </ScalarVariable>")
    out.append("  </ModelVariables>")
    outputs = [v for v in model.variables if v.causality == "output"]
    out.append("  <ModelStructure>")
    if outputs:
        out.append("    <Outputs>")
        for v in outputs:
            deps = " ".join(str(idx[d]) for d in v.depends_on)
            out.append(f'      <Unknown index="{idx[v.name]}" dependencies="{deps}"/>')
        out.append("    </Outputs>")
        out.append("    <InitialUnknowns>")
        for v in outputs:
            out.append(f'      <Unknown index="{idx[v.name]}"/>')
        out.append("    </InitialUnknowns>")
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def fmi3_xml(model: Model) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="3.0" modelName="{model.name}" instantiationToken="{model.token}"',
           f'  description="{html.escape(model.description)}" generationTool="frictionfmu fmugen"',
           '  variableNamingConvention="flat">',
           f'  <CoSimulation modelIdentifier="{model.name}" canHandleVariableCommunicationStepSize="true"',
           '    canGetAndSetFMUState="true" canSerializeFMUState="true" providesIntermediateUpdate="false"',
           '    hasEventMode="true" mightReturnEarlyFromDoStep="true"/>',
           _units_xml(model, "  "), _types_xml(model, 3, "  "), _log_categories_xml("  "),
           f'  <DefaultExperiment startTime="{model.start!r}" stopTime="{model.stop!r}" stepSize="{model.step!r}"/>',
           "  <ModelVariables>",
           '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"'
           f' declaredType="{UNITS["s"][0]}" description="simulation time"/>']
    for v in model.variables:
        tag = TYPES[v.type][1]
        init = f' initial="{v.initial}"' if v.initial else ""
        attrs = _declared_type(v) + (f' start="{_fmt(v.start, v.type)}"' if v.has_start else "")
        attrs += _range_attrs(v)
        out.append(f'    <{tag} name="{v.name}" valueReference="{v.vr}" causality="{v.causality}"'
                   f' variability="{v.variability}"{init}{attrs} description="{html.escape(v.description)}"/>')
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    names = {v.name: v for v in model.variables}
    for v in model.variables:
        if v.causality == "output":
            deps = " ".join(str(names[d].vr) for d in v.depends_on)
            out.append(f'    <Output valueReference="{v.vr}" dependencies="{deps}"/>')
    for v in model.variables:
        if v.causality == "output":
            out.append(f'    <InitialUnknown valueReference="{v.vr}"/>')
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def build_description_xml(model: Model) -> str:
    rows = "\n".join(f'      <SourceFile name="{n}"/>' for n in _source_names(model, 3))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{model.name}">\n'
            '    <SourceFileSet language="C11">\n'
            f"{rows}\n"
            '      <PreprocessorDefinition name="FMI3_OVERRIDE_FUNCTION_PREFIX" value="1"/>\n'
            "    </SourceFileSet>\n"
            '    <Library name="m"/>\n'
            "  </BuildConfiguration>\n</fmiBuildDescription>\n")


def _c_double(x: float | None, default: str) -> str:
    if x is None:
        return default
    return repr(float(x))


def _fast_range(v: Variable) -> tuple[float, float]:
    """[lo, hi] with: x finite and within the variable's range (ends open where exclusive) iff lo <= x <= hi.

    An exclusive end moves to the next double inward (x > m iff x >= nextafter(m, inf), exactly), an absent
    or infinite end to the largest finite double, so the two comparisons also refuse infinities and NaN.
    """
    big = sys.float_info.max
    lo = -big if v.min is None or v.type == "Boolean" else float(v.min)
    hi = big if v.max is None or v.type == "Boolean" else float(v.max)
    if v.min is not None and v.min_exclusive and v.type != "Boolean":
        lo = math.nextafter(lo, math.inf)
    if v.max is not None and v.max_exclusive and v.type != "Boolean":
        hi = math.nextafter(hi, -math.inf)
    return max(lo, -big), min(hi, big)


def vars_header(model: Model) -> str:
    names = {v.name: i for i, v in enumerate(model.variables)}
    lines = [f"/* Generated by tools/fmugen/fmugen.py from fmus/{model.name}/model.toml. Do not edit. */",
             "#ifndef MODEL_VARS_H", "#define MODEL_VARS_H", '#include "fmu_types.h"', "",
             f'#define MODEL_IDENTIFIER "{model.name}"', f'#define INSTANTIATION_TOKEN "{model.token}"',
             f"#define N_VARS {len(model.variables)}", f"#define MAX_VR {len(model.variables)}", "",
             "/* index of each variable in Instance.v[] (value reference = index + 1) */", "enum {"]
    lines += [f"    IX_{v.name} = {i}," for i, v in enumerate(model.variables)]
    feeds = {d for v in model.variables for d in v.depends_on}  # the inputs some output depends on
    rate_inputs = {v.rate_of: i for i, v in enumerate(model.variables) if v.rate_of}
    fast: list[str] = []
    lines += ["};", "", "static const VarInfo VAR_TABLE[N_VARS] = {"]
    for v in model.variables:
        ca = {"parameter": "CA_PARAMETER", "calculatedParameter": "CA_CALCULATED_PARAMETER", "input": "CA_INPUT",
              "output": "CA_OUTPUT", "local": "CA_LOCAL"}[v.causality]
        va = "VA_" + v.variability.upper()
        rate = names[v.rate_of] if v.rate_of else -1
        rate_input = rate_inputs.get(v.name, -1)
        lines.append(
            f'    {{"{v.name}", {v.vr}u, {TYPES[v.type][2]}, {ca}, {va}, {_c_double(v.start, "0.0")}, '
            f'{_c_double(v.min, "-HUGE_VAL")}, {_c_double(v.max, "HUGE_VAL")}, {int(v.min_exclusive)}, '
            f'{int(v.max_exclusive)}, "{v.unit}", {rate}, {rate_input}}},')
        lo, hi = _fast_range(v)
        fast.append(f"    {{{lo!r}, {hi!r}, SET_KEY({TYPES[v.type][2]}, {ca}, {va}), {TYPES[v.type][2]}, "
                    f"{int(v.causality != 'input' or v.name in feeds)}}}, /* {v.name} */")
    outputs = [i for i, v in enumerate(model.variables) if v.causality == "output"]
    contiguous = bool(outputs) and outputs == list(range(outputs[0], outputs[0] + len(outputs)))
    lines += ["};", "",
              "/* the FMI layer's per-variable facts for its common path (fmu_types.h VarFast) */",
              "static const VarFast VAR_FAST[N_VARS] = {", *fast, "};", "",
              "/* indices of the outputs in Instance.v[] (the per-step finiteness check walks only these);",
              " * OUTPUTS_CONTIGUOUS: they are one block, v[OUTPUT_IX[0]] .. v[OUTPUT_IX[0] + N_OUTPUTS - 1] */",
              f"#define N_OUTPUTS {len(outputs)}",
              f"static const int OUTPUT_IX[{max(len(outputs), 1)}] = {{{', '.join(map(str, outputs or [-1]))}}};",
              f"#define OUTPUTS_CONTIGUOUS {int(contiguous)}",
              "", "#endif", ""]
    return "\n".join(lines)


PLATFORM_NAMES = {"linux64": "Linux x86_64", "x86_64-linux": "Linux x86_64", "win64": "Windows x86_64",
                  "x86_64-windows": "Windows x86_64", "aarch64-linux": "Linux aarch64"}


def _platforms_html(platforms: dict[int, list[str]]) -> str:
    """The documentation's list of the binaries in each archive (the build decides which, see CMakeLists.txt)."""
    if not platforms:
        return ""
    rows = []
    for ver, folders in sorted(platforms.items()):
        cells = ", ".join(f"<code>binaries/{html.escape(f)}</code> ({PLATFORM_NAMES.get(f, f)})" for f in folders)
        rows.append(f"<tr><td>FMI {ver}.0</td><td>{cells}</td></tr>")
    return ("<h2>Platforms</h2>\n<p>Each archive carries a compiled binary for the platforms below and the C sources "
            "(<code>sources/</code>) for any other.</p>\n<table><tr><th>archive</th><th>binaries</th></tr>\n"
            + "\n".join(rows) + "\n</table>\n")


def _plot_caption(model: Model) -> str:
    """What result.png shows (docplot.py draws exactly this)."""
    text = (f"The default experiment (t = {model.start:g} to {model.stop:g} s, communication step "
            f"{model.step:g} s, no input set)")
    inp = model.plot.input
    if inp is not None:
        unit = next(v.unit for v in model.variables if v.name == inp.name)
        points = ", ".join(f"({t:g} s, {u:g} {unit})" for t, u in zip(inp.t, inp.values, strict=True))
        text += (f" and, dashed, the same experiment with the input <code>{inp.name}</code> piecewise linear "
                 f"through {points} (held after the last point), given exactly through <code>{inp.rate}</code>")
    return f"{text}. {html.escape(model.plot.caption)}".rstrip()


def doc_html(model: Model, platforms: dict[int, list[str]] | None = None) -> str:
    rows = []
    for v in model.variables:
        rng = ""
        if v.min is not None or v.max is not None:
            lo = "(" if v.min_exclusive else "["
            hi = ")" if v.max_exclusive else "]"
            rng = f"{lo}{'-inf' if v.min is None else v.min}, {'inf' if v.max is None else v.max}{hi}"
        start = _fmt(v.start, v.type) if v.has_start else "calculated"
        rows.append(f"<tr><td><code>{v.name}</code></td><td>{v.vr}</td><td>{v.causality}</td>"
                    f"<td>{v.variability}</td><td>{v.type}</td><td>{html.escape(v.unit)}</td><td>{start}</td>"
                    f"<td>{rng}</td><td>{html.escape(v.description)}</td></tr>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{model.name}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #999;padding:2px 6px}}code{{background:#eee}}</style></head>
<body><h1>{model.name}</h1>
<p>{html.escape(model.description)}</p>
{model.doc_html}
<h2>Variables</h2>
<p>SI units throughout. Value references are stable; the table is generated from the model's single
source of truth, <code>fmus/{model.name}/model.toml</code>.</p>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th>
<th>start</th><th>range</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
{_platforms_html(platforms or {})}<h2>Result</h2>
<p><img src="result.png" alt="result plot of the default experiment"></p>
<p>{_plot_caption(model)}</p>
</body></html>
"""


def generate(spec: Path, out: Path, platforms: dict[int, list[str]] | None = None) -> Model:
    model = load(spec)
    (out / "fmi2").mkdir(parents=True, exist_ok=True)
    (out / "fmi3").mkdir(parents=True, exist_ok=True)
    (out / "documentation").mkdir(parents=True, exist_ok=True)
    files = {
        out / "fmi2" / "modelDescription.xml": fmi2_xml(model),
        out / "fmi3" / "modelDescription.xml": fmi3_xml(model),
        out / "fmi3" / "buildDescription.xml": build_description_xml(model),
        out / "model_vars.h": vars_header(model),
        out / "sources2.txt": ";".join(all_sources(model, 2)),
        out / "sources3.txt": ";".join(all_sources(model, 3)),
        out / "documentation" / "index.html": doc_html(model, platforms),
    }
    for p, text in files.items():
        if not p.exists() or p.read_text() != text:
            p.write_text(text)
    return model


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", type=Path, help="fmus/<Name>/model.toml")
    ap.add_argument("--out", type=Path, required=True, help="output directory")
    ap.add_argument("--platforms2", default="", help="comma-separated binaries/ folders of the FMI 2.0 archive")
    ap.add_argument("--platforms3", default="", help="comma-separated binaries/ folders of the FMI 3.0 archive")
    args = ap.parse_args(argv)
    platforms = {v: [f for f in getattr(args, f"platforms{v}").split(",") if f] for v in (2, 3)}
    try:
        generate(args.spec, args.out, {v: f for v, f in platforms.items() if f})
    except SpecError as exc:
        print(f"fmugen: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
