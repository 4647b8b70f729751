"""Where the runs of a study execute: a Dask cluster (local or remote), and the FMU sent to its workers.

The workers of a real cluster are other machines with their own disks,
started by ``dask worker`` or a job queue, coming and going. The client
therefore sends the FMU's bytes, not its path: :func:`ship_fmu` registers a
:class:`ShipFmu` plugin with the scheduler, which hands it to every worker
now connected and to every worker that joins later; each writes the FMU once
into its own local directory, keyed by the FMU's SHA-256, and the tasks
load it from there (:func:`phaseplane.studies.runners.cached_runner`).

Imported only where Dask is used: importing ``distributed`` takes a third of
a second.
"""

import contextlib
import hashlib
import logging
import os
import shutil
from pathlib import Path

from distributed import WorkerPlugin

from .. import __version__
from ..errors import FmuFileError
from .runners import ShippedFmu, close_runners, file_sha256, fmu_guid


class CloseRunners(WorkerPlugin):
    """Close the worker's cached FMU instances (and delete their extracted files) when it shuts down."""

    name = "phaseplane-close-runners"
    idempotent = True  # registered again by the next client, it would close the instances its runs are using

    def teardown(self, worker):
        close_runners()


class ShipFmu(WorkerPlugin):
    """Write the client's FMU into each worker's local directory, once, checked by its SHA-256.

    Parameters
    ----------
    data : bytes
        The FMU file.
    fmu : ShippedFmu
        Its identity, what the tasks are given.
    """

    idempotent = True  # registering the same FMU again (the next study) sends nothing

    def __init__(self, data, fmu):
        self.data, self.fmu, self.version = data, fmu, __version__
        # The version too: a client of another release registers anew, and its workers are checked.
        self.name = f"phaseplane-{__version__}-fmu-{fmu.sha256[:20]}"

    def setup(self, worker):
        if self.version != __version__:
            raise ValueError(f"worker {worker.address} has phaseplane {__version__}, the client "
                             f"{self.version}: install the same version on every worker")
        if hashlib.sha256(self.data).hexdigest() != self.fmu.sha256:
            raise FmuFileError(f"the FMU {self.fmu.name} arrived changed at worker {worker.address}")
        path = self.fmu.copy_in(worker.local_directory)
        if path.is_file() and file_sha256(path) == self.fmu.sha256:
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial")
        partial.write_bytes(self.data)
        os.replace(partial, path)  # a task never sees half a file

    def teardown(self, worker):
        # Runners on the copy have it extracted elsewhere; CloseRunners closes them.
        shutil.rmtree(self.fmu.copy_in(worker.local_directory).parent, ignore_errors=True)


def ship_fmu(client, fmu_path):
    """Send the FMU at ``fmu_path`` to every worker of ``client``'s cluster, now and joining later.

    Returns
    -------
    ShippedFmu
        What the tasks are given to find their worker's copy.
    """
    path = Path(fmu_path)
    data = path.read_bytes()
    fmu = ShippedFmu(hashlib.sha256(data).hexdigest(), fmu_guid(path), path.name)
    _register(client, ShipFmu(data, fmu))
    return fmu


def _register(client, plugin):
    """Register ``plugin`` with every worker of ``client``'s cluster; ValueError naming why a worker cannot."""
    try:
        client.register_plugin(plugin)
    except (ValueError, OSError):
        raise  # the plugin's own message, saying what to do; or a connection lost (CommClosedError)
    except Exception as e:  # whatever a worker raised, e.g. it has no phaseplane to unpickle the plugin with
        reason = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise ValueError(f"a Dask worker could not set up phaseplane ({reason}): install phaseplane "
                         f"{__version__} on every worker") from e


@contextlib.contextmanager
def dask_client(scheduler=None, n_workers=None):
    """A Dask client: of the cluster at ``scheduler``, or of a LocalCluster started here.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, e.g. ``"tcp://10.0.0.5:8786"``. Its
        workers need phaseplane installed (the same version), not the FMU:
        each study sends it to them (:func:`ship_fmu`).
    n_workers : int, optional
        Worker processes of the LocalCluster (default: the CPU count), one
        thread each: the stepping loop holds the GIL, so that more threads
        would only hold more FMU instances.

    Yields
    ------
    distributed.Client
    """
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            _register(client, CloseRunners())
            yield client
        return
    n_workers = n_workers or os.cpu_count() or 1
    # Loopback only and no dashboard. The scheduler's HTTP server (health,
    # metrics) still starts: on a free port, not 8787, which another cluster may hold.
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        _register(client, CloseRunners())
        yield client
