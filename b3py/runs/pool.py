"""Where trials run: this process, local worker processes, or a Dask distributed cluster.

Every backend takes the same work list and yields ``(index, result)`` as results arrive, in
whatever order they finish; callers put results back in order by index. A trial's randomness is
in its arguments (its seed and index), so a result does not depend on the backend, the number of
workers or the order of completion.

The Dask backend needs the ``sweep`` extra (``pip install 'b3py[sweep]'``). When a worker process
dies mid-task, the scheduler runs the task again on another worker (Dask's own rescheduling); a
task that raises is not retried, because trials are deterministic and would raise again.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from b3py.base.errors import ConfigError

SWEEP_EXTRA = "pip install 'b3py[sweep]'"


def _worker_init() -> None:
    """Workers ignore Ctrl-C: the parent stops the pool and keeps what finished."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _indexed(item: tuple[int, Callable[[Any], Any], Any]) -> tuple[int, Any]:
    i, fn, args = item
    return i, fn(args)


class Pool:
    """``with Pool.open(jobs, cluster) as pool: for i, r in pool.run(fn, work): ...``"""

    where = "this process"

    def __enter__(self) -> Pool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        pass

    def run(self, fn: Callable[[Any], Any], work: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, args in enumerate(work):
            yield i, fn(args)

    @staticmethod
    def open(jobs: int = 1, cluster: str | None = None) -> Pool:
        if cluster:
            return DaskPool(cluster)
        if jobs > 1:
            return ProcessPool(jobs)
        return Pool()


class ProcessPool(Pool):
    """``jobs`` worker processes of this machine (multiprocessing), kept for the whole run."""

    def __init__(self, jobs: int):
        import multiprocessing as mp
        self.where = f"{jobs} local worker processes"
        self._jobs = jobs
        self._pool = mp.get_context().Pool(jobs, initializer=_worker_init)

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()

    def run(self, fn: Callable[[Any], Any], work: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """The work handed out a few tasks ahead of the workers, not all at once: with every
        task queued (100,000 trials), the pool's feeder thread sits on a full pipe, and a
        Ctrl-C's ``terminate`` could wait on it for ever."""
        import queue
        done: queue.SimpleQueue = queue.SimpleQueue()
        ahead = 2 * self._jobs
        pending = 0
        items = iter(enumerate(work))

        def submit() -> bool:
            nxt = next(items, None)
            if nxt is None:
                return False
            self._pool.apply_async(_indexed, ((nxt[0], fn, nxt[1]),), callback=done.put,
                                   error_callback=lambda e: done.put(_Failed(e)))
            return True
        while pending < ahead and submit():
            pending += 1
        while pending:
            while True:
                try:
                    got = done.get(timeout=0.25)  # (a Ctrl-C is seen between the waits)
                    break
                except queue.Empty:
                    continue
            pending -= 1
            if isinstance(got, _Failed):
                raise got.error
            if submit():
                pending += 1
            yield got


class _Failed:
    """A task's exception, passed back from a worker to be raised here."""

    def __init__(self, error: BaseException) -> None:
        self.error = error


class DaskPool(Pool):
    """The workers of a Dask distributed scheduler (``tcp://host:8786``)."""

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError(f"--cluster needs Dask distributed: {SWEEP_EXTRA}") from None
        import logging
        logging.getLogger("distributed").setLevel(logging.ERROR)  # its own reconnect chatter
        try:
            self._client = Client(address, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as e:
            raise ConfigError(f"--cluster {address}: cannot reach a Dask scheduler there ({e}); "
                              "start one with `dask scheduler` and workers with "
                              f"`dask worker {address}`") from None
        n = len(self._client.scheduler_info().get("workers", {}))
        self.where = f"the Dask cluster at {address} ({n} worker{'s' if n != 1 else ''})"

    def close(self) -> None:
        self._client.close()

    def run(self, fn: Callable[[Any], Any], work: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        from distributed import as_completed
        futures = [self._client.submit(_indexed, (i, fn, a), pure=False)
                   for i, a in enumerate(work)]
        try:
            for fut in as_completed(futures, loop=self._client.loop):
                yield fut.result()
        finally:
            self._client.cancel(futures)
