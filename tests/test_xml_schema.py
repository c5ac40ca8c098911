"""Every shipped modelDescription.xml (and FMI 3 buildDescription.xml) holds only what the FMI standard
defines: it validates against the standard's schemas (as fmpy ships them) made strict, i.e. with the lax
``anyAttribute`` wildcards removed, so that an attribute the standard lacks is an error (as in strict importers
such as fmi-sim) instead of being let through."""

from __future__ import annotations

import shutil
import zipfile
from functools import cache
from pathlib import Path

import fmpy
import pytest
from conftest import MODELS, VERSIONS, fmu_file
from lxml import etree

XS = "{http://www.w3.org/2001/XMLSchema}"
SCHEMA_DIR = Path(fmpy.__file__).parent / "schema"
ROOTS = {(2, "modelDescription.xml"): "fmi2/fmi2ModelDescription.xsd",
         (3, "modelDescription.xml"): "fmi3/fmi3ModelDescription.xsd",
         (3, "sources/buildDescription.xml"): "fmi3/fmi3BuildDescription.xsd"}


@cache
def _schema(version: int, member: str, strict: bool, where: str) -> etree.XMLSchema:
    """The standard's schema for one file; strict: a copy with every xs:anyAttribute removed."""
    src = SCHEMA_DIR / f"fmi{version}"
    dst = Path(where) / f"fmi{version}-{'strict' if strict else 'lax'}"
    if not dst.exists():
        shutil.copytree(src, dst)
        if strict:
            for xsd in dst.glob("*.xsd"):
                tree = etree.parse(str(xsd))
                for wildcard in tree.iter(f"{XS}anyAttribute"):
                    wildcard.getparent().remove(wildcard)
                tree.write(str(xsd))
    return etree.XMLSchema(etree.parse(str(dst / Path(ROOTS[(version, member)]).name)))


def _strict(version: int, member: str, tmp: Path) -> etree.XMLSchema:
    return _schema(version, member, True, str(tmp))


@pytest.fixture(scope="module")
def schema_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("schemas")


def test_the_strict_copy_has_no_wildcard_left(schema_dir: Path) -> None:
    for version in VERSIONS:
        _strict(version, "modelDescription.xml", schema_dir)
        for xsd in (schema_dir / f"fmi{version}-strict").glob("*.xsd"):
            assert "anyAttribute" not in xsd.read_text(), xsd


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_xml_validates_against_the_strict_standard_schema(model: str, version: int, schema_dir: Path) -> None:
    with zipfile.ZipFile(fmu_file(model, version)) as z:
        for (ver, member) in ROOTS:
            if ver != version:
                continue
            doc = etree.fromstring(z.read(member))
            schema = _strict(version, member, schema_dir)
            assert schema.validate(doc), f"{model} FMI {version} {member}: {schema.error_log}"


@pytest.mark.parametrize("version", VERSIONS)
def test_an_unknown_attribute_is_rejected(version: int, schema_dir: Path) -> None:
    with zipfile.ZipFile(fmu_file("FrictionMass", version)) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    doc.find("CoSimulation").set("canReturnEarly", "false")  # the attribute fmi-sim rejected (not FMI 3.0)
    strict = _strict(version, "modelDescription.xml", schema_dir)
    assert not strict.validate(doc)
    assert "canReturnEarly" in str(strict.error_log)
    if version == 3:  # the schema as shipped lets it through: the strict copy is what catches it
        assert _schema(3, "modelDescription.xml", False, str(schema_dir)).validate(doc)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_real_variables_take_their_unit_from_a_declared_type(model: str, version: int) -> None:
    with zipfile.ZipFile(fmu_file(model, version)) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    if version == 2:
        types = {t.get("name"): t.find("Real").get("unit") for t in doc.iter("SimpleType")}
        reals = [sv.find("Real") for sv in doc.iter("ScalarVariable") if sv.find("Real") is not None]
    else:
        types = {t.get("name"): t.get("unit") for t in doc.iter("Float64Type")}
        reals = list(doc.iter("Float64"))
    units = {u.get("name") for u in doc.iter("Unit")}
    assert reals and set(types.values()) <= units
    for r in reals:
        assert r.get("unit") is None and types.get(r.get("declaredType")) in units, etree.tostring(r)
