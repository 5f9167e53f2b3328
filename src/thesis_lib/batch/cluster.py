"""A Dask scheduler to send tasks to, reached within bounded time or refused with a reason.

:func:`connect` is the runner's pre-flight for ``--scheduler``: before the batch takes its
output lock or starts anything, the address must parse, a Dask scheduler must answer there
within ``timeout`` seconds, and at least one worker must join within the same time. Dask's
own connect timeout does not cover every failure: something else listening on the port (an
HTTP server) can keep the handshake waiting forever, and some replies are read as an
absurd message length. So the connection is made in a helper thread that the runner stops
waiting for at the deadline, and any error is turned into a :class:`SchedulerError` that
names the address, what went wrong and the fix.
"""

from __future__ import annotations

import threading
from typing import Any

#: Seconds to reach the scheduler, and again for its first worker.
CONNECT_TIMEOUT_S = 30.0
SCHEMES = ("tcp", "tls", "ws", "wss", "inproc")


class SchedulerError(RuntimeError):
    """The scheduler address is malformed, unreachable, not a Dask scheduler, or has no
    workers. The runner exits with code 2 on it, having written nothing."""


def check_address(address: str) -> str:
    """``address`` as ``scheme://host:port``, or :class:`SchedulerError` saying what is
    missing (a bare ``host:port`` gets ``tcp://``)."""
    text = (address or "").strip()
    scheme, _, rest = text.rpartition("://") if "://" in text else ("tcp", "", text)
    host, colon, port = rest.rpartition(":")
    problem = None
    if scheme not in SCHEMES:
        problem = f"unknown protocol {scheme!r} (use one of {', '.join(SCHEMES)})"
    elif scheme != "inproc" and (not colon or not host or not port.isdigit()
                                 or not 0 < int(port) < 65536):
        problem = "it needs a host and a port number from 1 to 65535"
    if problem:
        raise SchedulerError(f"--scheduler {address!r} is not a scheduler address: {problem}; "
                             "write it as tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786")
    return f"{scheme}://{rest}"


def _within(seconds: float, fn: Any, what: str) -> Any:
    """``fn()`` in a daemon thread, its result; :class:`SchedulerError` once ``seconds``
    have passed without one (the thread is left to Dask's own timeouts)."""
    out: dict[str, Any] = {}

    def call() -> None:
        try:
            out["value"] = fn()
        except BaseException as e:  # noqa: BLE001 - reported to the caller below
            out["error"] = e

    t = threading.Thread(target=call, name="dask-connect", daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        raise SchedulerError(f"{what}: no answer within {seconds:g} s")
    if "error" in out:
        e = out["error"]
        raise SchedulerError(f"{what}: {type(e).__name__}: {str(e)[:300]}") from None
    return out.get("value")


def connect(address: str, timeout: float = CONNECT_TIMEOUT_S) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address`` with at least one
    worker, within about ``2 * timeout`` seconds, or :class:`SchedulerError`."""
    from dask.distributed import Client

    address = check_address(address)
    fix = ("is `dask scheduler` running there, is the port open, and is it a Dask scheduler's "
           "port (not its dashboard's)?")
    client = _within(timeout, lambda: Client(address, timeout=f"{timeout}s"),
                     f"cannot reach the Dask scheduler at {address} ({fix})")
    try:
        _within(timeout, lambda: client.wait_for_workers(1, timeout=timeout),
                f"the Dask scheduler at {address} has no workers (start some with "
                f"`dask worker {address}`)")
    except SchedulerError:
        _within(5.0, client.close, "closing the client")
        raise
    return client


def worker_count(client: Any, timeout: float = 10.0) -> int:
    """How many workers the scheduler of ``client`` has now; 0 when it does not answer
    within ``timeout`` seconds (a scheduler gone counts as no workers)."""
    try:
        return len(_within(timeout, client.nthreads, "counting the workers") or {})
    except SchedulerError:
        return 0
