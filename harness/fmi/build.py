"""Build ``SteeringPendulum.fmu`` or ``TyreRelaxation.fmu`` (FMI 2.0 co-simulation) from its model package.

Each FMU is one model package (:data:`MODELS`): the steering pendulum's
(``fmu_src/steering_pendulum/``, installed as :mod:`phaseplane.model`), the
tyre's (``fmu_src/tyre_relaxation/``, :mod:`phaseplane.tyre`). It is packed into ``resources/`` under a name of its own,
``steering_pendulum_<hash>``, the hash being that of its sources; its binding
``fmi2slave.py`` goes beside it as pythonfmu's entry module
``steering_pendulum_<hash>_fmi2slave``, its relative imports made to name the
package. Python keeps one module per name in a process: under a shared name
an FMU would run whatever copy its host (or an earlier FMU) had imported
first, not the code it carries.

The modelDescription.xml that pythonfmu writes is completed (units, min/max,
InitialUnknowns), ``documentation/index.html`` is added, both from the packed
copy's own ``parameters.py``, and the archive is written so that the same
sources give the same bytes: sorted entries, fixed timestamps, a GUID that is
a hash of the content and of the build inputs (the bridge's source, the FMI
headers, the compiler and its flags), computed before the binary is compiled
and compiled into it, and no generation date (unless SOURCE_DATE_EPOCH is set,
which then fixes both).

On Linux the binary is the project's own FMI bridge (``fmi2_bridge.c``),
compiled here and linked to the build machine's libpython (see
:func:`bridge_binary`), so that a host that is not a Python process can load
it; without a C compiler, the Python headers or a shared libpython the build
warns and keeps pythonfmu's binary, which loads in Python hosts only. The
Windows binary is pythonfmu's.
"""

import contextlib
import dataclasses
import datetime
import functools
import hashlib
import html
import importlib
import math
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import uuid
import warnings
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

MODEL_NAME = "SteeringPendulum"  # the default model
LINUX_BINARY = f"binaries/linux64/{MODEL_NAME}.so"
# The FMI bridge, compiled by the build into LINUX_BINARY (package data).
BRIDGE_SOURCE = Path(__file__).with_name("fmi2_bridge.c")
# The FMI 2.0 standard's headers the bridge includes, from fmpy's c-code/.
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
# What both bridges compile with their own source (package data): the
# embedded Python, the loader, the slave's log and values (fmi_python.h).
SHARED_SOURCES = (Path(__file__).with_name("fmi_python.c"), Path(__file__).with_name("fmi_python.h"))


@dataclasses.dataclass(frozen=True)
class Bridge:
    """One FMI version's bridge: its C source, the standard's headers it includes (from fmpy's
    c-code/) and the macro the build passes the GUID (FMI 2.0) or instantiationToken (FMI 3.0) in."""

    source: Path
    headers: tuple
    token_macro: str
    binary_format: str  # its path in the FMU, of {model}

    def binary(self, model=MODEL_NAME):
        """The binary's path in the FMU of ``model``."""
        return self.binary_format.format(model=model)


FMI2_BRIDGE = Bridge(BRIDGE_SOURCE, FMI_HEADERS, "FMU_GUID", "binaries/linux64/{model}.so")
FMI3_BRIDGE = Bridge(Path(__file__).with_name("fmi3_bridge.c"),
                     ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"), "INSTANTIATION_TOKEN",
                     "binaries/x86_64-linux/{model}.so")
# -O2 -s: what the FMU ships; -Werror: a warning is a build failure.
BRIDGE_FLAGS = ("-shared", "-fPIC", "-O2", "-s", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-pthread")
# The test build (build(..., sanitize=True)): AddressSanitizer and UBSan, every
# finding fatal; it loads in a host that has libasan (see sanitizer_runtime).
SANITIZER_FLAGS = ("-shared", "-fPIC", "-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                   "-fno-sanitize-recover=all", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-pthread")

# SI base-unit exponents of every unit the variable tables use (rad is a
# base unit of its own in FMI 2.0).
BASE_UNITS = {
    "rad": {"rad": 1},
    "rad/s": {"s": -1, "rad": 1},
    "s": {"s": 1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

EQUATIONS = """\
luz(x, a) = x - a  if x > a,  0  if |x| <= a,  x + a  if x < -a    (freeplay dead zone)

M_w(t)    = luz(M_w0*sin(omega*t + phi), luz_gen) + M_ext           (M_ext held over a step)
M_spring  = k*luz(alpha, alpha_0)

slipping (alpha_dot != 0):
    J*alpha_ddot = M_w - M_spring - mu*alpha_dot - M_TK0*sgn(alpha_dot)
stuck (alpha_dot == 0):
    J*alpha_ddot = luz(M_w - M_spring, M_TS0)
    i.e. the wheel stays stuck while |M_w - M_spring| <= M_TS0 and breaks away towards
    sgn(M_w - M_spring) when the static friction moment is exceeded."""

TYRE_EQUATIONS = """\
sigma * d(beta)/dt = V*(alpha - beta) - e*alpha_dot      (alpha, alpha_dot held over a step)
M_tyre             = -K_t*beta

over a step of h s:  beta(h) = beta + (1 - exp(-x))*(alpha - beta) - e*alpha_dot*(h/sigma)*phi1(x),
                     x = V*h/sigma,  phi1(x) = (1 - exp(-x))/x,  phi1(0) = 1"""


@dataclasses.dataclass(frozen=True)
class Model:
    """What the build knows of a model package beyond its sources.

    ``name`` is the binding's slave class, the modelIdentifier and the file
    name; ``package`` the packed package's name before its hash; ``module``
    the installed package (``phaseplane.<module>``) built by default;
    ``about`` the documentation's HTML paragraphs before the bridge's.
    """

    name: str
    package: str
    module: str
    about: str


# The binding, fmi2slave.py, imports the model with relative imports; in the
# FMU it is pythonfmu's entry module, top level beside the packed package,
# so there they name the package.
BINDING = "fmi2slave.py"
# The FMI 3.0 FMU's binding (phaseplane.fmi.build3), which the FMI 2.0 FMU does not carry.
FMI3_BINDING = "fmi3slave.py"


def default_model_dir(model=MODEL_NAME):
    """The installed package's folder of ``model`` (:mod:`phaseplane.model`, :mod:`phaseplane.tyre`)."""
    package = importlib.import_module(f"phaseplane.{_model(model).module}")
    return Path(package.__file__).resolve().parent


def _model(name):
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}: the FMUs are {', '.join(MODELS)}")
    return MODELS[name]


def model_sources(model_dir):
    """The model package's Python files, ``{relative path: bytes}``, sorted."""
    model_dir = Path(model_dir)
    files = sorted(p for p in model_dir.rglob("*.py") if "__pycache__" not in p.parts)
    if not files:
        raise ValueError(f"no model package in {model_dir}: no Python file there")
    return {p.relative_to(model_dir).as_posix(): p.read_bytes() for p in files}


def package_name(sources, model=MODEL_NAME):
    """``steering_pendulum_<12 hex digits>`` (``tyre_relaxation_...``): the private name of a model package."""
    digest = hashlib.sha256()
    for name, data in sources.items():
        digest.update(name.encode() + b"\0" + data + b"\0")
    return f"{_model(model).package}_{digest.hexdigest()[:12]}"


def build(dest="dist", model_dir=None, sanitize=False, model=MODEL_NAME):
    """Build the FMU of ``model`` into directory ``dest``.

    Parameters
    ----------
    dest : str or path-like
        Output directory (created).
    model_dir : str or path-like, optional
        The model package's folder (default: the installed package, see
        :func:`default_model_dir`).
    sanitize : bool
        Compile the bridge with AddressSanitizer and UBSan (for tests; a
        host needs libasan first, see :func:`sanitizer_runtime`).
    model : {"SteeringPendulum", "TyreRelaxation"}
        Which FMU (:data:`MODELS`).

    Returns
    -------
    pathlib.Path
        Path of ``dest/<model>.fmu``.
    """
    sources = model_sources(model_dir or default_model_dir(model))
    sources.pop(FMI3_BINDING, None)
    package = package_name(sources, model)
    target = Path(dest) / f"{model}.fmu"
    target.parent.mkdir(parents=True, exist_ok=True)
    binding = sources.pop(BINDING)
    entries = {f"resources/{package}/{name}": data for name, data in sources.items()}
    entry = f"{package}_fmi2slave"
    entries[f"resources/{entry}.py"] = _entry_module(binding, package)
    entries["resources/slavemodule.txt"] = entry.encode()
    entries.update(_pythonfmu_runtime(model))
    with _packed(entries, package, entry, model) as (slave, parameters):
        root = slave(instance_name="build", resources="").to_xml(
            {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True})
        variables = {**parameters.PARAMETERS, **parameters.INPUTS, **parameters.OUTPUTS}
    complete_model_description(root, variables)
    entries["documentation/index.html"] = documentation(variables, _model(model)).encode("utf-8")
    flags = SANITIZER_FLAGS if sanitize else BRIDGE_FLAGS
    inputs = bridge_inputs(flags)
    guid = _content_guid(root, entries, inputs)
    if inputs is None:
        _keep_pythonfmu_binary(f"missing: {', '.join(_missing_build_tools())}", model)
    else:
        entries.update(bridge_binary(guid, resources_digest(entries), flags, model))
    entries["modelDescription.xml"] = ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
    _write_zip(target, entries)
    return target


def resources_digest(entries):
    """SHA-256 (hex) of the Python files under ``resources/``, as the bridge computes it at load.

    Relative paths sorted, each path and its bytes NUL-terminated: what the
    bridge's loader compares with what it finds in an extracted FMU.
    """
    digest = hashlib.sha256()
    for name in sorted(n.removeprefix("resources/") for n in entries if n.startswith("resources/") and n.endswith(".py")):
        digest.update(name.encode() + b"\0" + entries[f"resources/{name}"] + b"\0")
    return digest.hexdigest()


def _pythonfmu_runtime(model):
    """pythonfmu's Python package (the FMU carries it for hosts without one) and its binaries."""
    import pythonfmu

    here = Path(pythonfmu.__file__).parent
    entries = {f"resources/pythonfmu/{p.name}": p.read_bytes() for p in sorted(here.glob("*.py"))}
    for p in sorted((here / "resources" / "binaries").glob("*/*")):
        if p.suffix in (".so", ".dll", ".dylib"):
            entries[f"binaries/{p.parent.name}/{model}{p.suffix}"] = p.read_bytes()
    return entries


def _entry_module(binding, package):
    """The binding's source with its relative imports naming ``package``."""
    lines = binding.decode("utf-8").splitlines(keepends=True)
    relative = [i for i, line in enumerate(lines) if line.startswith("from .")]
    if not relative:
        raise ValueError(f"{BINDING} imports nothing from the model package (no 'from .' line)")
    for i in relative:
        lines[i] = f"from {package}." + lines[i].removeprefix("from .")
    return "".join(lines).encode("utf-8")


@contextlib.contextmanager
def _packed(entries, package, entry, model):
    """The packed binding class and parameter table, imported as the FMU will, and forgotten afterwards."""
    with tempfile.TemporaryDirectory(prefix="build_fmu_") as tmp:
        for name, data in entries.items():
            if name.startswith(f"resources/{package}") or name == f"resources/{entry}.py":
                path = Path(tmp, name.removeprefix("resources/"))
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
        sys.path.insert(0, tmp)
        try:
            yield (getattr(importlib.import_module(entry), model),
                   importlib.import_module(f"{package}.parameters"))
        finally:
            sys.path.remove(tmp)
            for name in [m for m in sys.modules if m == entry or m == package or m.startswith(package + ".")]:
                del sys.modules[name]


def fmi_header_dir():
    """The folder of the FMI 2.0 and 3.0 standards' headers (those of both bridges) that fmpy ships, or None."""
    import fmpy

    folder = Path(fmpy.__file__).parent / "c-code"
    headers = (*FMI2_BRIDGE.headers, *FMI3_BRIDGE.headers)
    return folder if all((folder / name).is_file() for name in headers) else None


@functools.lru_cache(maxsize=None)
def _compiler_identity(compiler):
    done = subprocess.run([compiler, "--version"], capture_output=True, text=True)
    return f"{os.path.realpath(compiler)}\n{done.stdout.strip()}"


def _missing_build_tools():
    """What this machine lacks to compile the bridge (empty if nothing)."""
    libpython, libdir = sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LIBDIR")
    return [what for what, ok in (
        ("a Linux build machine", sys.platform.startswith("linux")),
        ("a C compiler (cc or $CC)", shutil.which(os.environ.get("CC", "cc"))),
        ("a shared libpython", sysconfig.get_config_var("Py_ENABLE_SHARED") and libpython and libdir
         and Path(libdir, libpython).is_file()),
        ("the Python headers (Python.h)", Path(sysconfig.get_paths()["include"], "Python.h").is_file()),
        ("the FMI headers of fmpy (fmpy/c-code/fmi2Functions.h, fmi3Functions.h)", fmi_header_dir())) if not ok]


def bridge_inputs(flags=None, *, bridge=None):
    """Everything the binary of ``bridge`` (:data:`FMI2_BRIDGE`, :data:`FMI3_BRIDGE`) is compiled from,
    as text (None where it cannot be built here).

    The compiler (its path and ``--version``), the flags (default
    :data:`BRIDGE_FLAGS`), the bridge's sources, the FMI headers and the
    Python it links to: part of the FMU's GUID and of the cache key of
    :func:`phaseplane.fmi.default_fmu.default_fmu`.
    """
    if _missing_build_tools():
        return None
    bridge = bridge or FMI2_BRIDGE
    include, headers = Path(sysconfig.get_paths()["include"]), fmi_header_dir()
    libpython, libdir = sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LIBDIR")
    files = [bridge.source, *SHARED_SOURCES, include / "Python.h", *(headers / name for name in bridge.headers)]
    return "\n".join([_compiler_identity(shutil.which(os.environ.get("CC", "cc"))),
                      " ".join(BRIDGE_FLAGS if flags is None else flags), sys.version, f"{libdir}/{libpython}",
                      *(hashlib.sha256(path.read_bytes()).hexdigest() for path in files)])


def bridge_binary(guid, digest, flags=BRIDGE_FLAGS, model=MODEL_NAME, *, bridge=None, defines=()):
    """The Linux binary of ``model``'s FMU: the ``bridge``'s source (default :data:`FMI2_BRIDGE`) compiled
    against this Python.

    The bridge implements the FMI 2.0 co-simulation API over the slave's
    Python methods, as pythonfmu's binary does, without that binary's memory
    errors and with the standard's state machine, the GUID ``guid`` checked
    at instantiation and the Python files of ``resources/`` (SHA-256
    ``digest``, :func:`resources_digest`) told from hand-edited ones. It
    needs libpython (by soname, found through RUNPATH in this Python's
    LIBDIR, or in LD_LIBRARY_PATH, which takes precedence), so that a host
    that is not a Python process can load it; in a Python host it uses the
    host's interpreter.

    Returns
    -------
    dict
        ``{binaries/linux64/<model>.so: bytes}``, or empty (with a warning: pythonfmu's
        binary stays, which loads in Python hosts only) where the compiler fails.
    """
    libpython, libdir = sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LIBDIR")
    compiler, bridge = shutil.which(os.environ.get("CC", "cc")), bridge or FMI2_BRIDGE
    with tempfile.TemporaryDirectory(prefix="fmi_bridge_") as tmp:
        for source in (bridge.source, *SHARED_SOURCES):
            shutil.copyfile(source, Path(tmp, source.name))
        # Relative names, run in tmp: no temporary path reaches the output.
        done = subprocess.run(
            [compiler, *flags, "-I.", f"-I{sysconfig.get_paths()['include']}", f"-I{fmi_header_dir()}",
             f'-DMODEL_CLASS="{model}"', f'-D{bridge.token_macro}="{guid}"', f'-DRESOURCES_DIGEST="{digest}"',
             f'-DPY_PLATLIBDIR="{sysconfig.get_config_var("PLATLIBDIR") or "lib"}"', "-o", "fmu.so",
             *defines, bridge.source.name, SHARED_SOURCES[0].name, f"-L{libdir}", f"-l:{libpython}", "-ldl", "-Wl,-z,defs",
             # Never unmapped (as pythonfmu's C++ binary, whose unique symbols
             # make it so): a host's dlclose too many stays harmless.
             "-Wl,-z,nodelete", "-Wl,--enable-new-dtags", f"-Wl,-rpath,{libdir}"],
            cwd=tmp, capture_output=True, text=True)
        if done.returncode != 0:
            reason = f"{Path(compiler).name} failed: {(done.stderr.strip().splitlines() or ['no message'])[0]}"
            if bridge is not FMI2_BRIDGE:  # no pythonfmu binary to fall back on
                raise RuntimeError(f"cannot compile {bridge.source.name}: {reason}")
            return _keep_pythonfmu_binary(reason, model)
        return {bridge.binary(model): Path(tmp, "fmu.so").read_bytes()}


def sanitizer_runtime():
    """Path of the compiler's libasan, which a host of a sanitize=True build preloads; None without one."""
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return None
    done = subprocess.run([compiler, "-print-file-name=libasan.so"], capture_output=True, text=True)
    path = Path(done.stdout.strip())
    return path.resolve() if done.returncode == 0 and path.is_absolute() and path.exists() else None


def _keep_pythonfmu_binary(reason, model=MODEL_NAME):
    warnings.warn(f"{FMI2_BRIDGE.binary(model)} left as pythonfmu built it: it loads in Python hosts only "
                  f"({reason})", stacklevel=3)
    return {}


def complete_model_description(root, variables):
    """Add to pythonfmu's modelDescription what it cannot express.

    UnitDefinitions, the unit and min/max of each variable (``variables``:
    the model's table, by name), the InitialUnknowns, and no generation date
    unless SOURCE_DATE_EPOCH is set.
    """
    root.attrib.pop("generationDateAndTime")
    if "SOURCE_DATE_EPOCH" in os.environ:
        root.set("generationDateAndTime", _source_date().strftime("%Y-%m-%dT%H:%M:%SZ"))
    root.insert(list(root).index(root.find("CoSimulation")) + 1, _unit_definitions(variables))
    for scalar in root.find("ModelVariables"):
        spec = variables[scalar.get("name")]
        typed = scalar[0]
        if spec.unit:
            typed.set("unit", spec.unit)
        for attribute, value in (("min", spec.minimum), ("max", spec.maximum)):
            if value is not None:
                typed.set(attribute, _xml_number(value, spec.type))
    structure = root.find("ModelStructure")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for unknown in structure.find("Outputs"):
        ET.SubElement(initial, "Unknown", index=unknown.get("index"))


def _unit_definitions(variables):
    definitions = ET.Element("UnitDefinitions")
    for unit in dict.fromkeys(spec.unit for spec in variables.values() if spec.unit):
        element = ET.SubElement(definitions, "Unit", name=unit)
        ET.SubElement(element, "BaseUnit", {base: str(exponent) for base, exponent in BASE_UNITS[unit].items()})
    return definitions


def _xml_number(value, type_):
    # Same notation as pythonfmu's start values: 16 significant digits.
    return str(int(value)) if type_ == "Integer" else f"{value:.16g}"


def _source_date():
    return datetime.datetime.fromtimestamp(int(os.environ["SOURCE_DATE_EPOCH"]), datetime.timezone.utc)


def _content_guid(root, entries, inputs, attribute="guid"):
    """Set and return the modelDescription's guid (FMI 3.0: its ``attribute`` instantiationToken): a hash
    of the FMU's content (all but the binary to come) and of the bridge's build ``inputs``
    (:func:`bridge_inputs`; None for pythonfmu's binary)."""
    root.set(attribute, "")
    ET.indent(root)
    digest = hashlib.sha256(ET.tostring(root, encoding="UTF-8"))
    for name in sorted(entries):
        digest.update(name.encode("utf-8") + b"\0" + entries[name])
    digest.update(b"bridge\0" + (inputs or "pythonfmu's binary").encode())
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"urn:sha256:{digest.hexdigest()}"))
    root.set(attribute, guid)
    return guid


def _write_zip(target, entries):
    date_time = _source_date().timetuple()[:6] if "SOURCE_DATE_EPOCH" in os.environ else (1980, 1, 1, 0, 0, 0)
    with zipfile.ZipFile(target, "w") as zf:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=date_time)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # Unix, whatever the build platform
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            zf.writestr(info, entries[name], compresslevel=9)


def documentation(variables, model=None):
    """documentation/index.html of ``model`` (a :class:`Model`, default the pendulum's): its text, the bridge's
    and the table of ``variables`` (by name)."""
    model = model or MODELS[MODEL_NAME]
    rows = "\n".join(_variable_row(spec) for spec in variables.values())
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{model.name}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; }}
th, td {{ border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }}
td.number {{ text-align: right; }}
pre {{ background: #f6f6f6; padding: 0.8em; }}
</style>
</head>
<body>
<h1>{model.name}</h1>
{model.about}{_BRIDGE_ABOUT}<h2>Variables</h2>
<table>
<tr><th>Variable</th><th>Start</th><th>Unit</th><th>Causality</th><th>Variability</th>
<th>Allowed</th><th>Description</th></tr>
{rows}
</table>
</body>
</html>
"""


_PENDULUM_ABOUT = """\
<p>Torsional pendulum of a motorcycle steering system with angular freeplay and stick-slip
friction: eq. (14) of D. Żardecki and A. Dębowski, "Method of analysing torsional vibrations in
the motorcycle steering system in the phase plane", Archiwum Motoryzacji 76(2), 2017. The wheel of
inertia J sits on an elastic shaft of stiffness k mounted with freeplay 2*alpha_0; its bearing has
viscous damping mu and dry friction (kinetic M_TK0, static M_TS0).</p>
<p>The FMU implements the following equations:</p>
<pre>
{equations}
</pre>
<p>Solver 0 (<code>exact</code>, the default) locates the zero-velocity crossings, the freeplay
edges, breakaway and the generator's switching instants in time inside a communication step, and
solves each mode in closed form, so the result does not depend on the communication step size;
its breakaway threshold is max(M_TS0, M_TK0), the exact (Filippov) solution when M_TS0 &lt; M_TK0.
Solver 1 (<code>karnopp</code>) is the paper's Simulink scheme: a fixed internal step
<code>h_karnopp</code>, with |alpha_dot| &lt;= epsilon treated as stuck and the velocity reset
("hard zeroing").</p>
<p>A bad parameter or input value makes fmi2SetReal / fmi2SetInteger fail with fmi2Error and a log
message that names the variable and its allowed range (the bounds of omega and phi, {phase_limit}, are where
the phase omega*t + phi stops being resolved to 1e-10 rad). A step that cannot be taken, or whose
answer the solver cannot resolve, returns fmi2Discard with the reason in the log and leaves the FMU
where the step began: step size &lt;= 0, not finite or not at the FMU's time; more than {max_radians} rad of
the fastest mode max(omega, sqrt(k/J), mu/J), more than {max_events} events (exact solver) or {max_steps} internal
steps (karnopp) in one step, so that no step takes much more than a second; phases beyond {phase_limit}
rad; a motion that leaves floating point; an energy balance not closed to {balance}. fmi2DoStep after
fmi2Terminate is an error. Warnings and errors reach the host's logger whatever loggingOn says;
loggingOn switches the debug messages. FMU state get/set and serialisation are supported.</p>
"""
_TYRE_ABOUT = """\
<p>Transient slip of a tyre with relaxation length sigma, the first-order model of the shimmy of a
towed wheel (H. B. Pacejka, Tyre and Vehicle Dynamics: the non-steady-state tyre models): the slip
angle beta lags the wheel's steering angle alpha by the distance the wheel rolls, and the road's
aligning moment on the wheel is M_tyre = -K_t*beta. Coupled to the SteeringPendulum FMU (alpha,
alpha_dot in; M_tyre to its M_ext) it makes the steering shimmy system of phaseplane's
SteeringShimmy.ssp.</p>
<p>The FMU implements the following equations:</p>
<pre>
{}
</pre>
<p>With the inputs held over a communication step (FMI 2.0), the solution over the step is exact: the
slip relaxes exponentially, with the time constant sigma/V, towards alpha - e*alpha_dot/V; written
with phi1 the formula holds at V = 0 (the contact patch twisted by steering at standstill) and near
it without cancellation. V is tunable: set between steps, it takes effect from the next step.</p>
<p>A bad parameter or input value (not finite; V &lt; 0; sigma &lt;= 0) makes fmi2SetReal fail with
fmi2Error and a log message that names the variable and its allowed range; a step size &lt;= 0, not
finite or not at the FMU's time, or a slip that leaves floating point, returns fmi2Discard and leaves
the FMU where the step began. FMU state get/set and serialisation are supported.</p>
"""
# What the bridge does, the same in every FMU.
_BRIDGE_ABOUT = """\
<p>The calls follow FMI 2.0's co-simulation state machine: a call the standard does not allow in the
current state (e.g. fmi2SetupExperiment after initialization) returns fmi2Error with a log line naming
the state and changes nothing. fmi2Instantiate refuses (NULL, with a log line) a GUID other than this
modelDescription's. The Linux binary starts the Python whose libpython it loaded (in a Python host, it
uses the host's), isolated from PATH, PYTHONPATH, PYTHONHOME and the working directory; set
<code>PHASEPLANE_FMU_PYTHONHOME</code> to the prefix of another Python of the same version to start
that one instead. With loggingOn, fmi2Instantiate logs which Python runs and its prefix.</p>
"""



def _pendulum_about():
    """The pendulum's paragraphs, the limits they quote from the solver's constants."""
    from ..model.exact import MAX_EVENTS
    from ..model.karnopp import MAX_STEPS
    from ..model.model import BALANCE_TOLERANCE, MAX_RADIANS_PER_STEP
    from ..model.parameters import PHASE_LIMIT

    exponent = round(math.log2(PHASE_LIMIT))
    assert PHASE_LIMIT == 2.0 ** exponent, "PHASE_LIMIT is quoted as a power of two"
    return _PENDULUM_ABOUT.format(equations=html.escape(EQUATIONS), phase_limit=f"2^{exponent}",
                                  max_radians=f"{MAX_RADIANS_PER_STEP:g}", max_events=MAX_EVENTS,
                                  max_steps=MAX_STEPS, balance=f"{BALANCE_TOLERANCE:.0e}".replace("e-0", "e-"))


MODELS = {model.name: model for model in (
    Model("SteeringPendulum", "steering_pendulum", "model", _pendulum_about()),
    Model("TyreRelaxation", "tyre_relaxation", "tyre", _TYRE_ABOUT.format(html.escape(TYRE_EQUATIONS))),
)}


def _variable_row(spec):
    start = "" if spec.causality == "output" else repr(spec.start)
    allowed = spec.allowed() if spec.causality != "output" else ""
    cells = (f"<td>{spec.name}</td>", f'<td class="number">{start}</td>', f"<td>{spec.unit or ''}</td>",
             f"<td>{spec.causality}</td>", f"<td>{spec.variability}</td>", f"<td>{html.escape(allowed)}</td>",
             f"<td>{html.escape(spec.description)}</td>")
    return "<tr>" + "".join(cells) + "</tr>"

