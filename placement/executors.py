"""Where the sweep's tasks run: local worker processes (default), in-process, or a Dask cluster.

Every choice is a :class:`concurrent.futures.Executor`, so :mod:`placement.sweep` submits and
collects the same way everywhere:

* ``workers >= 1`` -> :class:`~concurrent.futures.ProcessPoolExecutor` with the ``spawn``
  start method (forking a process that already runs numba/matplotlib threads is unsafe);
* ``workers == 0`` -> :class:`InlineExecutor`, everything in this process (tests, debugging);
* ``dask="tcp://host:8786"`` -> ``distributed.Client(address).get_executor(pure=False)``
  (``pure=False``: a timing is not a pure function of its arguments, never deduplicate).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
from collections.abc import Iterator

from plumbing.errors import InputError


class InlineExecutor(cf.Executor):
    """Runs each submitted call immediately, in this process."""

    def submit(self, fn, /, *args, **kwargs):
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as err:  # delivered through the future, as any executor does
            fut.set_exception(err)
        return fut


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def make_executor(
    workers: int | None = None, dask: str | None = None, dask_timeout: float = 10.0
) -> Iterator[cf.Executor]:
    """Context manager yielding the executor; shuts it (and a Dask client) down on exit."""
    if dask:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - dask[distributed] is a dependency
            raise InputError(
                "<arg>", "the 'distributed' package is not installed", "--dask"
            ) from None
        try:
            client = Client(dask, timeout=f"{dask_timeout}s")
        except (OSError, TimeoutError) as err:
            raise InputError(dask, f"cannot reach the Dask scheduler ({err})", "--dask") from None
        except ValueError as err:  # an address distributed cannot parse ("bad addr", "x:y:z")
            raise InputError(dask, f"not a Dask scheduler address ({err})", "--dask") from None
        try:
            ex = client.get_executor(pure=False)
            yield ex
            ex.shutdown(wait=True)
        finally:
            client.close()
        return
    n = default_workers() if workers is None else workers
    if n < 0:
        raise InputError("<arg>", f"must be >= 0, got {n}", "--workers")
    if n == 0:
        yield InlineExecutor()
        return
    with cf.ProcessPoolExecutor(
        max_workers=n, mp_context=multiprocessing.get_context("spawn")
    ) as ex:
        yield ex


__all__ = ["InlineExecutor", "default_workers", "make_executor"]
