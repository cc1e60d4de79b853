"""Test-only ``dask worker --preload``: a case with ``steps: 77`` kills its worker process
(SIGKILL, as the kernel's out-of-memory killer would), every time it is tried."""

import os
import signal

import nhplan.batch.cluster

_run_case = nhplan.batch.cluster.run_case


def _run_case_or_die(job, *args, **kwargs):
    if job.data.get("steps") == 77:
        os.kill(os.getpid(), signal.SIGKILL)
    return _run_case(job, *args, **kwargs)


nhplan.batch.cluster.run_case = _run_case_or_die
