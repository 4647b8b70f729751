"""The model's exact solver compiled with numba: the FMU's own source, run at machine speed.

The solver (:mod:`phaseplane.model.exact` and the modules it imports) is
written as plain functions on floats and tuples, so that the FMU runs it in
any Python with the standard library only. Here a private copy of the model
package is imported and every one of its functions is compiled with
``numba.njit``: one source of the physics, two ways to run it.

The copy lives in the cache folder (:func:`phaseplane.fmi.default_fmu.cache_dir`)
under a name keyed by the model sources and numba's version, and numba keeps
the compiled code beside it (``cache=True``). numba keys its cache on the file
of each function only, not on what that function calls: a copy per set of
sources is what keeps a change in one module from running stale code
compiled from another.
"""

import hashlib
import importlib
import importlib.util
import inspect
import os
import shutil
import sys
import tempfile
from pathlib import Path

# The solver and what it imports, in import order.
SOLVER_MODULES = ("luz_tar", "excitation", "linear_ode", "events", "exact")

_SOLVER = None


def solver():
    """The compiled :mod:`phaseplane.model.exact` (a module whose functions are numba dispatchers).

    Without numba: :mod:`phaseplane.model.exact` itself, which gives the same
    numbers some 15 times slower (said once, on stderr).
    """
    global _SOLVER
    if _SOLVER is None:
        _SOLVER = _load()
    return _SOLVER


def _load():
    try:
        import numba
    except ModuleNotFoundError:
        return _plain()

    from ..fmi.build import default_model_dir, model_sources
    from ..fmi.default_fmu import cache_dir

    sources = {name: data for name, data in model_sources(default_model_dir()).items()
               if name[:-3] in SOLVER_MODULES}
    digest = hashlib.sha256(numba.__version__.encode())
    for name, data in sources.items():
        digest.update(name.encode() + b"\0" + data + b"\0")
    package = f"phaseplane_compiled_{digest.hexdigest()[:12]}"
    folder = cache_dir() / "numba" / package
    if not folder.is_dir():
        _write_package(folder, sources)
    if package not in sys.modules:
        spec = importlib.util.spec_from_file_location(package, folder / "__init__.py",
                                                      submodule_search_locations=[str(folder)])
        sys.modules[package] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[package])
    modules = [importlib.import_module(f"{package}.{name}") for name in SOLVER_MODULES]
    _compile(modules, numba)
    return modules[-1]


def _plain():
    """The solver as the FMU runs it, in plain Python, said once on stderr."""
    from .._extras import install_hint

    print("phaseplane: numba is not installed: the model's solver runs in plain Python, some 15 times slower "
          f"(for the compiled one: {install_hint('identification')})", file=sys.stderr)
    return importlib.import_module("..model.exact", __package__)


def _write_package(folder, sources):
    """The solver's sources as a package in ``folder``, whole or not at all (another process may race)."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    print(f"phaseplane: compiling the model's solver with numba into {folder} (once)", file=sys.stderr)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=".copy-"))
    tmp.chmod(0o755)  # as any folder of the cache, not mkdtemp's private 0o700
    (tmp / "__init__.py").write_text('"""A copy of the model\'s solver, compiled by numba."""\n')
    for name, data in sources.items():
        (tmp / name).write_bytes(data)
    try:
        os.replace(tmp, folder)
    except OSError:  # another process was first
        shutil.rmtree(tmp, ignore_errors=True)


def _compile(modules, numba):
    """Every function of ``modules`` replaced, wherever they name it, by its numba dispatcher.

    numba compiles on the first call and looks the functions a function
    calls up in its globals then: by that time they are dispatchers too.
    """
    dispatchers = {}
    for module in modules:
        for value in vars(module).values():
            if inspect.isfunction(value) and value.__module__ == module.__name__:
                dispatchers[value] = numba.njit(cache=True)(value)
    for module in modules:
        for name, value in list(vars(module).items()):
            if inspect.isfunction(value) and value in dispatchers:
                setattr(module, name, dispatchers[value])
