"""``polyplace batch --scheduler ADDRESS``: the jobs of a batch on a Dask cluster.

An optional extra (``pip install 'polyplace[distributed]'``). The client
sends each job with its input files' bytes (:attr:`batch.Task.inputs`), so
workers need no shared storage and none of the client's paths. Each worker
runs :func:`polyplace_cli.batch.execute`, which writes into a private
temporary folder and returns the files in memory; the client writes them, as
in a local run, so a cluster run leaves the same bytes as a local one.

When a worker dies mid-job, the scheduler starts the job again on another
worker (Dask's ``distributed.scheduler.allowed-failures`` times); the dead
attempt wrote nothing the client sees, and the client writes the one result
that comes back.
"""

from __future__ import annotations

import uuid
from typing import Callable

from .batch import JobResult, Status, Task, execute
from .errors import InputError

__all__ = ["run_on_cluster", "require_dask", "check_address"]

#: seconds to wait for the scheduler to answer
CONNECT_TIMEOUT = 10


def require_dask():
    """``dask.distributed``, or an InputError that says how to install it."""
    try:
        import dask.distributed as dd
    except ImportError:
        raise InputError(
            "--scheduler needs Dask distributed, which is not installed: "
            "pip install 'polyplace[distributed]'"
        ) from None
    return dd


def run_on_cluster(tasks: list[Task], address: str, finish: Callable[[JobResult], None]) -> int:
    """Run ``tasks`` on the cluster at ``address``; ``finish`` each result as it arrives.

    Returns the number of workers the cluster had when the batch began.
    """
    dd = require_dask()
    check_address(address)
    try:
        client = dd.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise InputError(f"--scheduler {address}: cannot reach a Dask scheduler there ({err})") from None
    futures: dict = {}
    try:
        workers = len(client.scheduler_info(n_workers=-1).get("workers", {})) \
            if _takes_n_workers(client) else len(client.scheduler_info().get("workers", {}))
        batch = uuid.uuid4().hex[:12]
        for t in tasks:
            # pure=False and a unique key: the same job given twice runs twice
            f = client.submit(execute, t, key=f"polyplace-{batch}-{t.index}-{t.name}", pure=False)
            futures[f] = t
        for f in dd.as_completed(list(futures), loop=client.loop):
            t = futures[f]
            try:
                result = f.result()
            except Exception as err:  # KilledWorker, or a worker that cannot import polyplace
                result = JobResult(t.index, t.name, str(t.job.path), Status.ERROR,
                                   message=f"on the cluster: {type(err).__name__}: {err}")
            finish(result)
            f.release()
        return workers
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        client.close()


def check_address(address: str) -> None:
    """An InputError for an address Dask cannot parse (``tcp://HOST:PORT``, or ``HOST:PORT``)."""
    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as err:
        raise InputError(f"--scheduler {address!r}: not a scheduler address like tcp://10.0.0.5:8786 ({err})") from None


def _takes_n_workers(client) -> bool:
    import inspect

    return "n_workers" in inspect.signature(client.scheduler_info).parameters
