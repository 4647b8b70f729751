"""A minimal FMI 2.0 co-simulation host in Python, ctypes only (no fmpy, no numpy).

usage: python ctypes_host.py BINARY GUID RESOURCE_URI VR_OUT STEPS

dlopens BINARY, instantiates it with logging off, initializes at t = 0,
takes STEPS steps of 1 ms, prints the Real VR_OUT at the end, terminates,
frees the instance, dlcloses BINARY and exits; the exit code is 0 only if
every call returned fmi2OK. Started in hundreds of processes by
test_host_processes.py: quick to start, and what it checks is the FMU's
behaviour at exit in a Python host.
"""

import ctypes
import sys

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


def log(_environment, instance, status, category, message):
    print(f"[{instance.decode()} {status} {(category or b'').decode()}] {message.decode()}", file=sys.stderr)


def main(binary, guid, resources, vr_out, steps):
    library = ctypes.CDLL(binary)
    library.fmi2Instantiate.restype = ctypes.c_void_p
    library.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                        ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
    for name in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                 "fmi2DoStep", "fmi2GetReal", "fmi2Terminate"):
        getattr(library, name).restype = ctypes.c_int
    library.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                            ctypes.c_int, ctypes.c_double]
    library.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    library.fmi2GetReal.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                                    ctypes.POINTER(ctypes.c_double)]
    for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2FreeInstance"):
        getattr(library, name).argtypes = [ctypes.c_void_p]
    callbacks = Callbacks(LOGGER(log))
    c = library.fmi2Instantiate(b"ctypes_host", 1, guid.encode(), resources.encode(), ctypes.byref(callbacks), 0, 0)
    if not c:
        return 4
    statuses = [library.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), library.fmi2EnterInitializationMode(c),
                library.fmi2ExitInitializationMode(c)]
    statuses += [library.fmi2DoStep(c, i * 1e-3, 1e-3, 1) for i in range(steps)]
    vr, value = ctypes.c_uint(vr_out), ctypes.c_double()
    statuses.append(library.fmi2GetReal(c, ctypes.byref(vr), 1, ctypes.byref(value)))
    print(repr(value.value))
    statuses.append(library.fmi2Terminate(c))
    library.fmi2FreeInstance(c)
    dlclose = ctypes.CDLL(None).dlclose
    dlclose.argtypes = [ctypes.c_void_p]
    statuses.append(dlclose(library._handle))
    return 0 if not any(statuses) else 5


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5])))
