"""The SSP 1.0 vocabulary both directions share: namespaces, the annotation types we write and read, the
mapping between FMI variable types and SSP type elements, value text, and validation of our XML against
the standard's schemas.

The schemas are the normative SSP 1.0 XSD files that fmpy ships (``fmpy/ssp/schema``); validation uses
lxml (an fmpy dependency).

Engines read the XML with fixed prefixes (libcosim's parser looks nodes up as ``ssd:Component``,
``ssv:Real``, ``osp:Algorithm``): every file we write uses exactly the prefixes in :data:`NS`.
"""

from __future__ import annotations

import math
from pathlib import Path

import fmpy
from lxml import etree  # fmpy's dependency

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
}
FMU_MIME = "application/x-fmu-sharedlibrary"
SSV_MIME = "application/x-ssp-parameter-set"
SSD_NAME = "SystemStructure.ssd"

# libcosim (Open Simulation Platform): the DefaultExperiment annotation that carries the fixed step
OSP_TYPE = "com.opensimulationplatform"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
# ours: what SSP 1.0 cannot say (FMI version, coupling order, the [[signals]] time tables)
FX_TYPE = "org.frictionfmu.scenario"
FX_NS = "https://frictionfmu.invalid/ssp-annotation"  # names the annotation's vocabulary, not a location

# FMI variable type -> SSP type element (ssc:/ssv: Real, Integer, Boolean); FMI 3 names included
SSP_TYPE = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Integer": "Integer", "Int32": "Integer",
            "Int16": "Integer", "Int8": "Integer", "UInt32": "Integer", "UInt16": "Integer", "UInt8": "Integer",
            "Boolean": "Boolean", "Enumeration": "Enumeration", "String": "String"}
VALUE_TYPES = ("Real", "Integer", "Boolean")  # the ones a scenario's numbers can hold


def q(prefix: str, local: str) -> str:
    """Clark name ``{uri}local`` for lxml."""
    return f"{{{NS[prefix]}}}{local}"


def format_value(v: float, ssp_type: str) -> str:
    """A scenario number as XML text of type ``ssp_type`` (an SSP ``value`` attribute, a container's start value):
    an Integer as an integer, a Boolean as true/false, a Real by repr."""
    if ssp_type == "Integer":
        return str(int(v))
    if ssp_type == "Boolean":
        return "true" if v else "false"
    return repr(float(v))


def parse_value(text: str | None, ssp_type: str) -> float:
    """The number an SSP ``value`` attribute holds; ValueError names the problem."""
    if text is None:
        raise ValueError("has no value attribute")
    s = text.strip()
    if ssp_type == "Boolean":
        if s in ("true", "1"):
            return 1.0
        if s in ("false", "0"):
            return 0.0
        raise ValueError(f"value {text!r} is not an xs:boolean (true, false, 1, 0)")
    if ssp_type == "Integer":
        try:
            return float(int(s))
        except ValueError:
            raise ValueError(f"value {text!r} is not an integer") from None
    try:
        x = float(s)
    except ValueError:
        raise ValueError(f"value {text!r} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"value {text!r} is not finite")
    return x


def _schema_dir() -> Path:
    return Path(fmpy.__file__).parent / "ssp" / "schema"


def schema_errors(xml: bytes, kind: str) -> list[str]:
    """Validate an SSD (``kind="ssd"``) or SSV (``"ssv"``) document against the SSP 1.0 schema; the
    errors (line: message), empty when valid."""
    name = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd"}[kind]
    schema = etree.XMLSchema(etree.parse(str(_schema_dir() / name)))
    doc = etree.fromstring(xml)
    if schema.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]
