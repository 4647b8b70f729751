"""The built FMU's package: modelDescription.xml against parameters.py, documentation, reproducibility."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from phaseplane.fmi.build import BASE_UNITS, build
from phaseplane.model.parameters import INPUTS, OUTPUTS, PARAMETERS

VARIABLES = {**PARAMETERS, **INPUTS, **OUTPUTS}
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def md(fmu_path):
    return read_model_description(str(fmu_path))


def _number(text):
    return None if text is None else float(text)


def test_fmpy_validate_finds_no_problem(fmu_path):
    assert validate_fmu(str(fmu_path)) == []


def test_variables_are_those_of_the_table_in_order(md):
    assert [v.name for v in md.modelVariables] == list(VARIABLES)


@pytest.mark.parametrize("name", VARIABLES)
def test_variable_matches_the_table(md, name):
    spec, variable = VARIABLES[name], {v.name: v for v in md.modelVariables}[name]
    assert (variable.type, variable.causality, variable.variability) == (spec.type, spec.causality, spec.variability)
    assert variable.description == spec.description
    assert variable.unit == spec.unit
    assert _number(variable.min) == spec.minimum
    assert _number(variable.max) == spec.maximum
    if spec.causality != "output":
        assert _number(variable.start) == spec.start


def test_every_real_has_a_declared_unit_with_its_base_units(md):
    declared = {unit.name: unit.baseUnit for unit in md.unitDefinitions}
    for variable in md.modelVariables:
        if variable.type == "Real":
            assert variable.unit in declared, variable.name
    for name, base in declared.items():
        exponents = {b: getattr(base, b) for b in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if getattr(base, b)}
        assert exponents == BASE_UNITS[name]


def test_integer_and_boolean_variables_are_not_continuous(md):
    for variable in md.modelVariables:
        if variable.type in ("Integer", "Boolean"):
            assert variable.variability in ("fixed", "tunable", "discrete"), variable.name
    assert {v.name: v.variability for v in md.modelVariables}["stuck"] == "discrete"


def test_initial_unknowns_are_the_outputs(md):
    names = [unknown.variable.name for unknown in md.initialUnknowns]
    assert names == [unknown.variable.name for unknown in md.outputs] == list(OUTPUTS)


def test_default_experiment_is_0_to_20_s(md):
    experiment = md.defaultExperiment
    assert (float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)) == (0.0, 20.0, 1e-3)


def test_identity_and_capabilities(md):
    assert md.modelName == md.coSimulation.modelIdentifier == "SteeringPendulum"
    assert md.description
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_documentation_lists_every_variable(fmu_path):
    with zipfile.ZipFile(fmu_path) as zf:
        page = zf.read("documentation/index.html").decode("utf-8")
    for name in VARIABLES:
        assert f"<td>{name}</td>" in page
    assert "J*alpha_ddot" in page


def test_build_is_byte_reproducible(fmu_path, tmp_path):
    assert build(tmp_path).read_bytes() == fmu_path.read_bytes()


def test_fmu_runs_from_its_own_resources(fmu_path):
    # The FMU's model package is loaded from the copy bundled in its
    # resources/ folder, under the build's own name (nothing else is
    # installed in a foreign host's Python).
    with zipfile.ZipFile(fmu_path) as zf:
        package = zf.read("resources/slavemodule.txt").decode().removesuffix("_entry")
    assert package.startswith("steering_pendulum_")
    script = ("import sys; from phaseplane.fmi.driver import FmuRunner\n"
              "with FmuRunner(sys.argv[1]) as r:\n"
              "    r.run({}, 0.01, 1e-3)\n"
              f"    print(sys.modules[{package!r}].__file__); print(r.unzip_dir)\n")
    out = subprocess.run([sys.executable, "-c", script, str(fmu_path)], cwd=REPO, capture_output=True,
                         text=True, check=True).stdout.split("\n")
    assert Path(out[0]).is_relative_to(Path(out[1], "resources"))
