"""Where the runs of a study execute: a Dask cluster (local or remote), or this process.

Imported only where Dask is used: importing ``distributed`` takes a third of
a second.
"""

import contextlib
import logging
import os

from distributed import WorkerPlugin

from .runners import close_runners


class CloseRunners(WorkerPlugin):
    """Close the worker's cached FMU instances (and delete their extracted files) when it shuts down."""

    name = "phaseplane-close-runners"

    def teardown(self, worker):
        close_runners()


@contextlib.contextmanager
def dask_client(scheduler=None, n_workers=None):
    """A Dask client: of the cluster at ``scheduler``, or of a LocalCluster started here.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, e.g. ``"tcp://10.0.0.5:8786"``; its
        workers must see the FMU file at the same path.
    n_workers : int, optional
        Worker processes of the LocalCluster (default: the CPU count), one
        thread each: the FMU instance is not thread-safe, and the stepping
        loop holds the GIL anyway.

    Yields
    ------
    distributed.Client
    """
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            client.register_plugin(CloseRunners())
            yield client
        return
    n_workers = n_workers or os.cpu_count() or 1
    # Loopback only and no dashboard. The scheduler's HTTP server (health,
    # metrics) still starts: on a free port, not 8787, which another cluster may hold.
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.register_plugin(CloseRunners())
        yield client
