"""Child process of test_memory.py: load the FMU hard, print resident set sizes as JSON.

usage: python rss_worker.py steps FMU N  |  python rss_worker.py instances FMU N

Runs in its own process so that the numbers are the FMU's alone and a crash
fails the test instead of killing pytest.
"""

import json
import os
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2True

from phaseplane.fmi.driver import FmuRunner

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_bytes():
    """Resident set size now (the second field of /proc/self/statm, in pages)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


def many_steps(fmu, n, step=1e-5):
    """One run of ``n`` steps; RSS after a tenth (warm) and at the end."""
    with FmuRunner(fmu) as runner:
        runner.start({})
        do_step, component = runner.fmu.fmi2DoStep, runner.fmu.component
        samples = {}
        for i in range(n):
            do_step(component, i * step, step, fmi2True)
            if i + 1 in (n // 10, n):
                samples[i + 1] = rss_bytes()
        alpha = runner.fmu.getReal([runner.variables["alpha"].valueReference])[0]
    return {"rss": samples, "alpha": alpha}


def many_instances(fmu, n):
    """``n`` instances, each instantiated, stepped, terminated and freed in turn; RSS at n/10 and n."""
    md = read_model_description(fmu)
    unzipped = extract(fmu)
    samples = {}
    for i in range(n):
        instance = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=f"instance{i}")
        instance.instantiate()
        instance.setupExperiment(startTime=0.0)
        instance.enterInitializationMode()
        instance.exitInitializationMode()
        for k in range(10):
            instance.doStep(k * 1e-3, 1e-3)
        instance.terminate()
        instance.freeInstance()  # fmpy: fmi2FreeInstance, then dlclose
        if i + 1 in (n // 10, n):
            samples[i + 1] = rss_bytes()
    return {"rss": samples}


if __name__ == "__main__":
    mode, fmu, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    print(json.dumps((many_steps if mode == "steps" else many_instances)(fmu, count)))
