"""Sweeps on a Dask cluster (``dask.distributed``, optional: ``pip install
'inertial_dr[cluster]'``): the scheduler address check, the wait for workers and the
bounded gathering of batches when workers are lost."""

from __future__ import annotations

import contextlib
import re
import time

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sweep.futures import _rows_or_failure
from inertial_dr.sweep.progress import _POLL_S, _Rows
from inertial_dr.sweep.runs import run_job

_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://)?(\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+):([0-9]{1,5})$")


def check_scheduler_address(address, name: str = "scheduler address") -> str:
    """``address`` if it reads as a Dask scheduler address ``[PROTOCOL://]HOST:PORT``.

    Parameters
    ----------
    address : str
        e.g. ``"tcp://10.0.0.5:8786"`` or ``"tcp://[::1]:8786"``.
    name : str
        What to call it in the error.

    Returns
    -------
    str
        ``address``.

    Raises
    ------
    ConfigurationError
        Not a string of that form, or a port outside 1–65535.
    """
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise ConfigurationError(f"{name} must look like tcp://HOST:PORT, got {address!r}")
    return address


def _run_dask(rows: _Rows, executor, run, timeout_s: float, batch_size: int) -> None:
    try:
        from dask.distributed import Client
        from dask.distributed import wait as dask_wait
    except ImportError:
        raise ConfigurationError(
            "running on a Dask cluster needs dask.distributed: pip install 'inertial_dr[cluster]'"
        ) from None
    own = isinstance(executor, str)
    if own:
        check_scheduler_address(executor)
        try:
            client = Client(executor, timeout=timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigurationError(f"cannot reach the Dask scheduler at {executor!r}: {exc}") from None
    elif isinstance(executor, Client):
        client = executor
    else:
        raise ConfigurationError(
            f"executor must be None, a concurrent.futures.Executor, a dask.distributed.Client or a "
            f"scheduler address, got {type(executor).__name__}"
        )
    futures = []
    try:
        try:
            client.wait_for_workers(1, timeout=timeout_s)
        except TimeoutError:
            rows.lose_pending(f"not run: no Dask worker joined the scheduler {client.scheduler.address} "
                              f"within {timeout_s:g} s")
            return
        units = rows.units(max(1, sum(client.nthreads().values())), batch_size)
        futures = client.map(run_job, [[rows.scenarios[i] for i in u] for u in units], run=run, pure=False)
        index = {f.key: u for u, f in zip(units, futures)}
        pending = set(futures)
        no_workers_since = None
        while pending:
            try:
                done, pending = dask_wait(list(pending), timeout=_POLL_S, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = ()
            for fut in done:
                u = index[fut.key]
                for i, row in zip(u, _rows_or_failure(fut, [rows.scenarios[i] for i in u])):
                    rows.done(i, row)
            if not pending:
                break
            if client.nthreads():
                no_workers_since = None
            elif no_workers_since is None:
                no_workers_since = time.monotonic()
            elif time.monotonic() - no_workers_since > timeout_s:
                rows.lose_pending(f"not finished: the Dask cluster had no worker for {timeout_s:g} s "
                                  "(every worker lost)")
                return
            if rows.stalled():
                rows.lose_pending(rows.stall_message())
                return
    finally:
        if futures:
            with contextlib.suppress(Exception):  # best effort: the scheduler may be gone too
                client.cancel(futures)
        if own:
            client.close()
