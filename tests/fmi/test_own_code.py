"""Each FMU runs the code it carries, whatever the process has imported and whatever other FMU it loaded."""

import importlib
import pkgutil
import shutil
import subprocess
import sys
import zipfile

import pytest

import phaseplane
from phaseplane.fmi.build import build
from phaseplane.fmi.driver import FmuRunner

RUN = {"parameters": {}, "t_stop": 2.0, "step_size": 1e-3}
# Twice the inertia by default: what a changed model would be. (Not in the
# solver alone: the model's energy check, which takes J from the
# parameters, would refuse the first step with an event.)
ORIGINAL = '_p("J", 0.5, "kg.m2"'
ALTERED = '_p("J", 1.0, "kg.m2"'


@pytest.fixture(scope="module")
def altered_fmu(tmp_path_factory):
    """An FMU built from a copy of the model sources with J doubled by default."""
    from conftest import MODEL_DIR

    sources = tmp_path_factory.mktemp("altered") / "steering_pendulum"
    shutil.copytree(MODEL_DIR, sources, ignore=shutil.ignore_patterns("__pycache__"))
    table = sources / "parameters.py"
    assert ORIGINAL in table.read_text()
    table.write_text(table.read_text().replace(ORIGINAL, ALTERED))
    return build(tmp_path_factory.mktemp("altered_fmu"), sources)


def alone(fmu):
    """alpha(2 s) of a run of ``fmu`` in a fresh interpreter that imports nothing but the driver."""
    script = ("import sys; from phaseplane.fmi.driver import FmuRunner\n"
              "with FmuRunner(sys.argv[1]) as r:\n"
              f"    print(repr(float(r.run(**{RUN!r})['alpha'][-1])))\n")
    done = subprocess.run([sys.executable, "-c", script, str(fmu)], capture_output=True, text=True, check=True)
    return float(done.stdout)


def in_this_process(fmu):
    with FmuRunner(fmu) as runner:
        return float(runner.run(**RUN)["alpha"][-1])


@pytest.mark.slow
def test_two_builds_keep_apart_in_one_process(fmu_path, altered_fmu):
    # Every module of the package imported first, the model included.
    for module in pkgutil.walk_packages(phaseplane.__path__, "phaseplane."):
        if not module.name.endswith("__main__"):
            importlib.import_module(module.name)
    assert "phaseplane.model.exact" in sys.modules
    original, altered = alone(fmu_path), alone(altered_fmu)
    assert abs(altered - original) > 1e-4  # the change shows: alpha(2 s) = 0.01809 vs 0.01827 rad
    for _ in range(2):  # in turns, each loaded again after the other
        assert in_this_process(fmu_path) == original
        assert in_this_process(altered_fmu) == altered


def hand_edited(fmu, target, module, old, new):
    """A copy of ``fmu`` unzipped, the model package's ``module`` edited (``old`` -> ``new``) and zipped again,
    as a user would do by hand: the modelDescription and the binary stay as they were."""
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        edited = [name for name in zin.namelist()
                  if name.startswith("resources/steering_pendulum_") and name.endswith(f"/{module}")]
        assert len(edited) == 1
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == edited[0]:
                assert old in data.decode()
                data = data.decode().replace(old, new).encode()
            zout.writestr(info, data)
    return target


def test_a_hand_edited_fmu_runs_its_own_code_after_the_original(fmu_path, tmp_path):
    """Both carry the same module names; the edited one must not run the original's modules (nor the
    original the edited one's), whichever the process loaded first."""
    edited = hand_edited(fmu_path, tmp_path / "SteeringPendulum.fmu", "parameters.py", ORIGINAL, ALTERED)
    original_alone, edited_alone = alone(fmu_path), alone(edited)
    assert abs(edited_alone - original_alone) > 1e-4
    for _ in range(2):
        assert in_this_process(fmu_path) == original_alone
        assert in_this_process(edited) == edited_alone
    with FmuRunner(edited) as runner:  # the instantiation says so
        assert any("are not those this binary was built with (edited by hand?)" in m for _, m in runner.log)
