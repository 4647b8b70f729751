"""The package's own FMUs, built on first use and cached, and the choice of FMU a function is given.

The cache folder is ``$PHASEPLANE_CACHE`` if set, else
``$XDG_CACHE_HOME/phaseplane`` (``~/.cache/phaseplane``). An FMU there is
keyed by everything its bytes depend on: the model sources, this package's
version and build code, pythonfmu's version, the Python that builds it (the
Linux binary records that Python's libpython) and the bridge's build inputs
(its source, the FMI headers, the compiler and its flags:
:func:`~phaseplane.fmi.build.bridge_inputs`). A new key builds anew.

Each cached FMU has its SHA-256 beside it (``SteeringPendulum.fmu.sha256``),
checked before every use: a truncated, emptied or otherwise damaged FMU is
rebuilt, with a warning. A build goes to a temporary ``.build-<pid>-*``
folder and is moved into place whole, so two processes may share the cache;
the folders of builds whose process is gone (killed) are removed.
"""

import hashlib
import os
import re
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

from .build import MODEL_NAME, bridge_inputs, build, default_model_dir, model_sources, package_name


def cache_dir() -> Path:
    """The folder cached FMUs are kept in (see the module docstring)."""
    if os.environ.get("PHASEPLANE_CACHE"):
        return Path(os.environ["PHASEPLANE_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "phaseplane"


def _build_key(model=MODEL_NAME):
    import pythonfmu

    from .. import __version__

    identity = [package_name(model_sources(default_model_dir(model)), model), __version__, pythonfmu.__version__,
                sys.version, os.path.realpath(sys.executable), Path(__file__).with_name("build.py").read_text(),
                bridge_inputs() or "pythonfmu's binary"]
    return hashlib.sha256("\0".join(identity).encode()).hexdigest()[:16]


def _sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _damage(target):
    """Why the cached FMU ``target`` cannot be used (None if it can): its SHA-256 checked against the one kept."""
    checksum = target.with_name(target.name + ".sha256")
    if not checksum.is_file():
        return "its SHA-256 file is missing"
    kept = checksum.read_text().split()[:1]
    actual = _sha256(target)
    return None if kept == [actual] else f"SHA-256 {actual} ({target.stat().st_size} bytes), not {kept[0] if kept else 'none'}"


def _remove_leftovers(root):
    """Remove the .build-<pid>-* folders under ``root`` whose building process no longer runs."""
    for folder in root.glob("*/.build-*"):
        match = re.match(r"\.build-(\d+)-", folder.name)
        if match and not _running(int(match.group(1))):
            shutil.rmtree(folder, ignore_errors=True)


def _running(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def default_fmu(model=MODEL_NAME) -> Path:
    """Path of the package's own ``<model>.fmu``, built into :func:`cache_dir` if not there yet.

    Parameters
    ----------
    model : {"SteeringPendulum", "TyreRelaxation"}
        Which FMU.
    """
    target = cache_dir() / _build_key(model) / f"{model}.fmu"
    if target.is_file():
        damage = _damage(target)
        if damage is None:
            return target
        warnings.warn(f"the cached FMU {target} is damaged ({damage}): rebuilding it", stacklevel=2)
    target.parent.mkdir(parents=True, exist_ok=True)
    _remove_leftovers(cache_dir())
    print(f"phaseplane: building the package's {model}.fmu into {target.parent} (once)", file=sys.stderr)
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=f".build-{os.getpid()}-") as tmp:
        built = build(tmp, model=model)
        checksum = built.with_name(built.name + ".sha256")
        checksum.write_text(f"{_sha256(built)}  {model}.fmu\n")
        # Each whole or not at all, also with another process building; the
        # checksum first: an FMU without its checksum is rebuilt.
        os.replace(checksum, target.with_name(checksum.name))
        os.replace(built, target)
    return target


def resolve_fmu(fmu=None, model=MODEL_NAME) -> Path:
    """The FMU to use: ``fmu`` if given (it must exist), else the package's own ``model`` (:func:`default_fmu`).

    Raises
    ------
    ValueError
        If ``fmu`` is given but is not a file.
    """
    if fmu is None:
        return default_fmu(model)
    path = Path(fmu)
    if not path.is_file():
        raise ValueError(f"FMU not found: {path} (build one with: phaseplane build-fmu --dest DIR; "
                         "or give no FMU to use the package's own)")
    return path
