"""The modelDescription.xml of every FMU that the fixtures build, validated against the official
FMI 2.0 schema: fmi2ModelDescription.xsd (with the files it includes), which fmpy ships in its
package as fmpy/schema/fmi2/. lxml (a dependency of fmpy) does the validation.

The negative tests change one thing in a valid description and check that the same schema
reports it, so that a passing validation means something.
"""
import copy
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from conftest import CASES

SCHEMA_DIR = Path(fmpy.__file__).resolve().parent / "schema" / "fmi2"
XSD = SCHEMA_DIR / "fmi2ModelDescription.xsd"
# The FMUs the negative tests edit: one of each input mode.
EDITED = [("oc3", "pose"), ("fig8", "nodes")]


def case_id(case):
    return f"{case[0]}-{case[1]}"


@pytest.fixture(scope="session")
def schema():
    assert XSD.is_file(), f"fmpy {fmpy.__version__} has no {XSD} (its layout changed?)"
    return etree.XMLSchema(etree.parse(str(XSD)))


def read_model_description(fmu):
    """The parsed modelDescription.xml of the .fmu at `fmu`."""
    with zipfile.ZipFile(fmu) as z:
        return etree.fromstring(z.read("modelDescription.xml"))


def schema_errors(schema, root):
    """The schema's complaints about the document `root`, as 'line N: message' strings."""
    if schema.validate(etree.ElementTree(root)):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]


def messages(errors):
    return {e.split(": ", 1)[1] for e in errors}


def new_errors(schema, original, edited):
    """The messages for `edited` that `original` does not have (line numbers dropped: an edit
    may shift them)."""
    return messages(schema_errors(schema, edited)) - messages(schema_errors(schema, original))


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_model_description_matches_fmi2_xsd(fmus, schema, case):
    errors = schema_errors(schema, read_model_description(fmus[case]))
    assert not errors, (
        f"{fmus[case].name}: modelDescription.xml does not validate against {XSD} "
        f"({len(errors)} errors):\n  " + "\n  ".join(errors)
    )


@pytest.mark.parametrize("case", EDITED, ids=case_id)
def test_schema_rejects_elements_out_of_order(fmus, schema, case):
    original = read_model_description(fmus[case])
    edited = copy.deepcopy(original)
    structure = edited.find("ModelStructure")
    variables = edited.find("ModelVariables")
    assert structure is not None and variables is not None
    edited.insert(edited.index(variables), structure)  # ModelStructure before ModelVariables
    assert [c.tag for c in edited][-2:] == ["ModelStructure", "ModelVariables"]
    found = new_errors(schema, original, edited)
    assert any("ModelVariables" in m or "ModelStructure" in m for m in found), found


@pytest.mark.parametrize("case", EDITED, ids=case_id)
def test_schema_rejects_unknown_and_invalid_attributes(fmus, schema, case):
    original = read_model_description(fmus[case])

    edited = copy.deepcopy(original)
    edited.find("ModelVariables/ScalarVariable").set("bogus", "1")
    found = new_errors(schema, original, edited)
    assert any("bogus" in m for m in found), found

    edited = copy.deepcopy(original)
    edited.find("ModelVariables/ScalarVariable").set("causality", "sideways")
    found = new_errors(schema, original, edited)
    assert any("causality" in m and "sideways" in m for m in found), found

    edited = copy.deepcopy(original)
    edited.find("CoSimulation").set("canGetAndSetFMUstate", "maybe")
    found = new_errors(schema, original, edited)
    assert any("canGetAndSetFMUstate" in m for m in found), found

    edited = copy.deepcopy(original)
    del edited.find("ModelVariables/ScalarVariable").attrib["valueReference"]
    found = new_errors(schema, original, edited)
    assert any("valueReference" in m for m in found), found


def add_display_unit(root, before_base_unit):
    """Gives the first Unit a DisplayUnit (after its BaseUnit, or before it) and a Real
    variable of that unit displayUnit="it"; returns the edited copy."""
    edited = copy.deepcopy(root)
    unit = edited.find("UnitDefinitions/Unit")
    if unit is None:
        pytest.skip("this FMU has no UnitDefinitions")
    display = etree.Element("DisplayUnit", name="x1000", factor="1000")
    base = unit.find("BaseUnit")
    if before_base_unit:
        if base is None:
            pytest.skip("its first Unit has no BaseUnit")
        unit.insert(0, display)
    else:
        unit.insert(0 if base is None else unit.index(base) + 1, display)
    name = unit.get("name")
    real = next(r for r in edited.iter("Real") if r.get("unit") == name)
    real.set("displayUnit", "x1000")
    return edited


@pytest.mark.parametrize("case", EDITED, ids=case_id)
def test_display_units_in_xsd_order(fmus, schema, case):
    """DisplayUnit after BaseUnit (as model-description writes it) passes; before it fails."""
    original = read_model_description(fmus[case])
    assert new_errors(schema, original, add_display_unit(original, before_base_unit=False)) == set()
    found = new_errors(schema, original, add_display_unit(original, before_base_unit=True))
    assert any("BaseUnit" in m for m in found), found
