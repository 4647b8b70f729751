"""One FMU instance per FMU and process, kept between the runs of a study.

Loading an FMU (unzip, load the binary, instantiate) costs far more than a
short run; a Dask worker, or this process when serial, therefore keeps one
:class:`~phaseplane.fmi.driver.FmuRunner` per FMU and resets it between runs:
one per thread, since an FMU instance is not to be stepped from two threads
at once (a ``dask worker`` runs as many threads as the machine has cores
unless told ``--nthreads 1``).

A task names its FMU by a path when it runs in this process, or by a
:class:`ShippedFmu` on Dask: the client sends the FMU's bytes to every worker
(:class:`phaseplane.studies.cluster.ShipFmu`), which keeps them in its own
local directory, so no path of the client's needs to exist on the workers.
"""

import dataclasses
import hashlib
import threading
from pathlib import Path

from fmpy import read_model_description

from ..errors import FmuFileError
from ..fmi.driver import FmuRunner

_RUNNERS = {}  # (thread id, path or SHA-256) -> FmuRunner of this process (a Dask worker, or the client)
# fmpy changes the process's working directory while it loads an FMU's binary: one load at a time, or
# a thread's load could leave the process in another's extracted FMU, deleted with it.
_LOADING = threading.Lock()


@dataclasses.dataclass(frozen=True)
class ShippedFmu:
    """An FMU sent to the Dask workers: what a task gets instead of a path.

    Attributes
    ----------
    sha256 : str
        Hex digest of the file's bytes.
    guid : str
        The GUID of its model description.
    name : str
        Its file name on the client, for messages.
    """

    sha256: str
    guid: str
    name: str

    def copy_in(self, directory):
        """Where a worker whose local directory is ``directory`` keeps its copy."""
        return Path(directory, "phaseplane-fmu", self.sha256, self.name)


def fmu_guid(fmu_path):
    """The GUID of the FMU's model description (part of every run key)."""
    return read_model_description(str(fmu_path)).guid


def file_sha256(path):
    """Hex SHA-256 of the file's bytes."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def cached_runner(fmu):
    """This process's FmuRunner on ``fmu`` (a path, or a ShippedFmu on a Dask worker), made on first use."""
    key = _key(fmu)
    if key not in _RUNNERS:
        with _LOADING:
            _RUNNERS[key] = FmuRunner(fmu) if not isinstance(fmu, ShippedFmu) else _shipped_runner(fmu)
    return _RUNNERS[key]


def _shipped_runner(fmu):
    """A runner on this worker's copy of ``fmu``, checked to be the client's FMU (SHA-256 and GUID)."""
    from distributed import get_worker  # only ever called inside a Dask task

    worker = get_worker()
    path = fmu.copy_in(worker.local_directory)
    if not path.is_file():
        raise FmuFileError(f"the FMU {fmu.name} (sha256 {fmu.sha256[:12]}) was not received by worker "
                           f"{worker.address}: see that worker's log for why its set-up failed")
    digest = file_sha256(path)
    if digest != fmu.sha256:
        raise FmuFileError(f"worker {worker.address} holds a changed copy of {fmu.name}: sha256 {digest[:12]}, "
                           f"the client's {fmu.sha256[:12]}")
    runner = FmuRunner(path)
    if runner.model_description.guid != fmu.guid:
        runner.close()
        raise FmuFileError(f"worker {worker.address}: {fmu.name} has the GUID {runner.model_description.guid}, "
                           f"the client's {fmu.guid}")
    return runner


def _key(fmu):
    """This thread's key of ``fmu`` in the cache."""
    return threading.get_ident(), fmu.sha256 if isinstance(fmu, ShippedFmu) else str(fmu)


def close_runners():
    """Close every cached FmuRunner of this process, of every thread (frees the instances, deletes extracted
    files): when no run is going on."""
    while _RUNNERS:
        _RUNNERS.popitem()[1].close()


def discard_runner(fmu):
    """Close and forget this thread's runner on ``fmu``: its next run gets a new instance."""
    runner = _RUNNERS.pop(_key(fmu), None)
    if runner is not None:
        runner.close()
