"""_extras: a module of a missing extra is named with its extra and pip command, in one line.

A missing module is made here as Python itself does it (``sys.modules[name] = None``:
``import name`` raises ModuleNotFoundError), in a fresh interpreter where the
package has imported nothing yet.
"""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from phaseplane._extras import EXTRA_OF, extra_imports
from phaseplane.errors import MissingExtra

PYPROJECT = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]


def _without(module, code):
    """Run ``code`` in a fresh Python in which ``module`` cannot be imported."""
    script = f"import sys; sys.modules[{module!r}] = None\n{code}"
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)


def test_each_extras_module_is_installed_by_that_extra_and_not_by_the_core():
    extras = PYPROJECT["optional-dependencies"]
    core = " ".join(PYPROJECT["dependencies"])
    for module, extra in EXTRA_OF.items():
        if module == "llvmlite":  # numba's own dependency
            continue
        requirement = {"distributed": "dask[distributed]"}.get(module, module)
        assert any(r.startswith(requirement) for r in extras[extra]), (module, extra)
        assert module not in core
    (every,) = extras["all"]
    assert sorted(every.removeprefix("phaseplane[").removesuffix("]").split(",")) == sorted({*EXTRA_OF.values()})


def test_a_module_of_an_extra_is_named_with_its_extra_and_others_are_left_alone(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(MissingExtra, match=r"pyarrow is not installed: .*'studies' extra "
                                           r"\(pip install 'phaseplane\[studies\]'\)"):
        with extra_imports():
            import pyarrow.csv  # noqa: F401
    monkeypatch.setitem(sys.modules, "no_such_module_here", None)
    with pytest.raises(ModuleNotFoundError) as error:
        with extra_imports():
            import no_such_module_here  # noqa: F401
    assert not isinstance(error.value, MissingExtra)


def test_a_command_whose_extra_is_missing_says_which_in_one_line(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text("[grid]\nk = [100.0]\n")
    done = _without("pyarrow", "from phaseplane.cli import main\n"
                               f"sys.exit(main(['sweep', {str(spec)!r}, '--out', {str(tmp_path / 'out')!r}]))")
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["phaseplane: error: pyarrow is not installed: it comes with phaseplane's "
                                        "'studies' extra (pip install 'phaseplane[studies]')"]


def test_the_api_names_the_extra_of_a_function_that_needs_one():
    done = _without("pyarrow", "import phaseplane\ntry:\n    phaseplane.frequency_response\n"
                               "except ImportError as e:\n    print(type(e).__name__, e)")
    assert done.returncode == 0, done.stderr
    assert done.stdout == ("MissingExtra pyarrow is not installed: it comes with phaseplane's 'studies' extra "
                           "(pip install 'phaseplane[studies]')\n")


def test_libcosim_without_its_extra_is_named(tmp_path):
    done = _without("libcosimpy", "from phaseplane.coupled.hosts import run_libcosim\n"
                                  f"run_libcosim({str(tmp_path / 'x.ssp')!r}, 1.0, 0.1)")
    assert done.returncode == 1
    assert done.stderr.strip().splitlines()[-1] == ("phaseplane.errors.MissingExtra: libcosimpy is not installed: "
                                                   "it comes with phaseplane's 'cosim' extra "
                                                   "(pip install 'phaseplane[cosim]')")


def test_a_study_on_dask_without_distributed_names_the_extra():
    done = _without("distributed", "import phaseplane\ntry:\n    phaseplane.frequency_response([5.0], workers=1)\n"
                                   "except ImportError as e:\n    print(type(e).__name__, e)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("MissingExtra distributed is not installed: it comes with phaseplane's 'studies'")


# What the core install runs: simulate, analyze, run, paper, regress, the builds, identify and diagnose.
CORE_MODULES = ("simulation", "analysis.readings", "cli.experiments", "studies.paper", "studies.regress",
                "fmi.build", "fmi.build3", "fmi.default_fmu", "coupled.ssp", "coupled.master",
                "identification.estimate", "identification.diagnose", "plotting.identify", "cli")


def test_the_core_commands_import_no_module_of_an_extra():
    blocked = "; ".join(f"sys.modules[{m!r}] = None" for m in EXTRA_OF)
    imports = "; ".join(f"importlib.import_module('phaseplane.{m}')" for m in CORE_MODULES)
    done = subprocess.run([sys.executable, "-c", f"import importlib, sys; {blocked}; {imports}; "
                           "from phaseplane.cli import build_parser; build_parser()"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
