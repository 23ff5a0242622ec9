"""The recording sinks' one delivery path: a bus tap, a host that feeds the sinks, one flush rule.

The MCAP recorder, the Rerun logger and the live Foxglove recorder are sinks: objects with
``handle(msg)``, ``flush()`` and ``close()``.  :class:`RecordingSinks` takes them as specs
(``name -> (factory, args)``; the host builds each with ``factory(*args)``), and its
:meth:`~RecordingSinks.tap` goes in ``Bus.taps``: every published message is put in a queue, and
the robot never waits for a sink.  A sender thread takes the messages in batches to the host,
:func:`serve`, which hands each message to every sink and flushes them all by one
:class:`~runtime.recording.flush_policy.FlushPolicy` (at most a second of wall time after the
oldest unflushed message: the recorder's crash window).

Where :func:`serve` runs is the only difference between the two modes:

* ``process`` (the default): in a child process, fed over a pipe.  CDR encoding and Rerun
  logging are Python work; in the run's process they compete with the event loop for the GIL,
  in a child they run on the other core.  If the parent is killed (``kill -9``) the pipe reaches
  EOF and the child still closes the files properly: the recording then has everything the
  parent had sent.  SIGINT/SIGTERM are ignored in the child (the parent handles them and closes
  the pipe).  If the child cannot start (e.g. a script without the ``__main__`` guard cannot
  spawn), the sinks are built in this process and served from the sender thread: nothing is
  lost, the messages waited in the queue.
* ``thread``: on the sender thread of the run's process.

Replay and ``to_rrd`` call a sink's ``handle`` directly: a file written after the fact has no
crash window and no robot to keep from waiting.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections.abc import Callable

from runtime.recording.flush_policy import FlushPolicy

log = logging.getLogger(__name__)
_STOP = object()
BATCH = 512  # messages per hand-over (fewer, larger pipe sends)
IDLE_S = 0.25  # how long the host waits for messages before it looks at the flush policy
MODES = ("process", "thread")


def serve(sinks: dict, next_batch: Callable[[float], tuple[list, bool]], flush_s: float = 1.0):
    """Feed every sink each message of each batch until the stop, flushing by one policy; then
    close them all.  Returns per sink its ``close()`` stats and ``handle_errors``.

    ``next_batch(timeout)`` gives ``(messages, stop)``; no messages within the timeout is
    ``([], False)``.  One bad message, or one failing sink, never loses the others."""
    policy = FlushPolicy(flush_s)
    errors = {name: 0 for name in sinks}
    cpu = {name: 0.0 for name in sinks}  # thread CPU seconds per sink (the run's benchmark)
    clock = time.thread_time
    try:
        while True:
            batch, stop = next_batch(IDLE_S)
            now = time.monotonic()
            if batch:
                policy.wrote(now)
            # sink by sink over the batch: the sinks are independent, each sees the bus order
            for name, s in sinks.items():
                c0 = clock()
                for m in batch:
                    try:
                        s.handle(m)
                    except Exception as err:  # noqa: BLE001 -- a bad message must not kill the sink
                        errors[name] += 1
                        if errors[name] <= 5:
                            log.error("%s sink: %s: %s", name, type(m).__name__, err)
                cpu[name] += clock() - c0
            if policy.due(now) or stop:
                for name, s in sinks.items():
                    c0 = clock()
                    try:
                        s.flush()
                    except Exception as err:  # noqa: BLE001
                        log.error("%s sink flush: %s", name, err)
                    cpu[name] += clock() - c0
                policy.flushed()
            if stop:
                break
    finally:
        stats: dict = {}
        for name, s in sinks.items():
            c0 = clock()
            try:
                st = s.close()
                stats[name] = st if isinstance(st, dict) else {}
            except Exception as err:  # noqa: BLE001
                stats[name] = {"error": str(err)}
            stats[name]["handle_errors"] = errors[name]
            stats[name]["cpu_s"] = round(cpu[name] + clock() - c0, 3)
    return stats


def _build(specs: dict) -> dict:
    return {name: factory(*args) for name, (factory, args) in specs.items()}


class RecordingSinks:
    """The sinks of a run, fed from ``Bus.taps`` (see the module doc).

    ``maxsize``: messages waiting beyond that are dropped and counted (:attr:`dropped`) instead
    of growing without bound behind a sink that cannot keep up."""

    name = "sinks"

    def __init__(
        self,
        specs: dict,
        mode: str = "process",
        *,
        maxsize: int = 500_000,
        flush_s: float = 1.0,
        start_timeout_s: float = 120.0,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"sink mode must be one of {MODES}, got {mode!r}")
        self.specs = specs
        self.mode = mode
        self.names = list(specs)
        self.maxsize = int(maxsize)
        self.flush_s = float(flush_s)
        self.start_timeout_s = start_timeout_s
        self.q: queue.SimpleQueue = queue.SimpleQueue()
        self.dropped = 0
        self.sent = 0
        self.sender_cpu_s = 0.0  # the sender thread's CPU time (pickling, or serving in-thread)
        self.error: str | None = None
        self.stats: dict = {}
        self.proc = None
        self._local: dict | None = None  # the sinks when they are served in this process
        if mode == "process":
            self._start_child()
        else:
            self._local = _build(specs)  # a sink that cannot start fails the run up front
        self._thread = threading.Thread(target=self._send_loop, name="sinks-sender", daemon=True)
        self._thread.start()

    def tap(self, msg) -> None:
        """``Bus.taps`` callback: queue the message (never blocks)."""
        if self.q.qsize() >= self.maxsize:
            self.dropped += 1
            return
        self.q.put(msg)

    # --- the sender thread ------------------------------------------------------------------------
    def _next_batch(self, timeout: float | None = None) -> tuple[list, bool]:
        """Up to ``BATCH`` queued messages, and whether the stop mark came.

        Messages can still be tapped after ``close()`` queued the stop mark (a camera thread
        logging a retry, say), so the mark may sit in the middle of a batch: everything after
        it is dropped, and the loop ends.  Looking only at the batch's last item once left the
        sender waiting forever (and ``close()`` with it)."""
        batch: list = []
        try:
            item = self.q.get(timeout=timeout)
        except queue.Empty:
            return batch, False
        while True:
            if item is _STOP:
                return batch, True
            batch.append(item)
            if len(batch) >= BATCH:
                return batch, False
            try:
                item = self.q.get_nowait()
            except queue.Empty:
                return batch, False

    def _gathered_batch(self, timeout: float) -> tuple[list, bool]:
        batch = self._next_batch(timeout)
        if batch[0] and not batch[1]:
            time.sleep(0.005)  # let messages gather: fewer, larger hand-overs
        return batch

    def _send_loop(self) -> None:
        c0 = time.thread_time()
        try:
            self._send_loop_inner()
        finally:
            self.sender_cpu_s = time.thread_time() - c0

    def _send_loop_inner(self) -> None:
        if self._local is None:
            if self._child_ready():
                self._send_to_child()
                return
            log.warning("%s; recording in-process instead", self.error)
            try:
                self._local = _build(self.specs)
                self.error = None
            except Exception as err:  # noqa: BLE001 -- reported by close(), which fails the run
                self.error = f"{self.error}; in-process too: {err}"
                while True:  # keep the queue from growing; close() reports the error
                    batch, stop = self._next_batch()
                    self.dropped += len(batch)
                    if stop:
                        return
        self.stats = serve(self._local, self._gathered_batch, self.flush_s)

    # --- the child process ------------------------------------------------------------------------
    def _start_child(self) -> None:
        import multiprocessing as mp

        # spawn, not fork: a fork would copy whatever locks other threads (OpenCV's, Rerun's,
        # an earlier run's) hold at that moment.  The child's imports overlap the robot's setup.
        ctx = mp.get_context("spawn")
        r, w = ctx.Pipe(duplex=False)
        res_r, res_w = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(
            target=_child_main,
            args=(r, w, res_w, self.specs, self.flush_s),
            name="rctag-sinks",
            daemon=False,
        )
        self.proc.start()
        r.close()
        res_w.close()
        self.conn = w
        self.res = res_r

    def _child_ready(self) -> bool:
        if not self.res.poll(self.start_timeout_s):
            self.error = "the recording process did not start"
            return False
        try:
            status = self.res.recv()
        except EOFError:
            status = "it exited"
        if status != "ready":
            self.error = f"the recording process failed: {status}"
            return False
        return True

    def _send_to_child(self) -> None:
        while True:
            batch, stop = self._gathered_batch(None)
            if batch:
                try:
                    self.conn.send(batch)
                    self.sent += len(batch)
                except (OSError, EOFError, ValueError):
                    self.dropped += len(batch)
            if stop:
                return

    def close(self, timeout: float = 120.0) -> dict:
        """Write everything queued, close the sinks; returns per sink its stats."""
        self.q.put(_STOP)
        self._thread.join(timeout)
        if self.proc is not None and self._local is None and self.error is None:
            with contextlib.suppress(OSError, ValueError):
                self.conn.send(None)
            self.conn.close()
            if self.res.poll(timeout):
                try:
                    self.stats = self.res.recv()
                except EOFError:
                    self.stats = {}
        if self.proc is not None:
            self.proc.join(10 if self._local is None else 1)
            if self.proc.is_alive():
                self.proc.kill()
        if self.error:
            raise RuntimeError(self.error)
        return self.stats


def make_mcap(path, site, placement, rig, attachments, metadata):
    from runtime.recording import McapRecorder

    return McapRecorder(path, site, placement, rig, attachments=attachments, metadata=metadata)


def make_rerun(sink, site, placement, rig, save_path=None):
    from runtime.recording.rerun_logger import RerunLogger

    return RerunLogger(sink, site, placement, rig, save_path=save_path)


def make_foxglove(host, port, site, placement, rig, metadata):
    from runtime.recording.foxglove_live import make_live_recorder

    return make_live_recorder(host, port, site, placement, rig, metadata)


def _child_main(r, w, res_w, specs, flush_s) -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    w.close()  # so the pipe reaches EOF when the parent dies
    try:
        sinks = _build(specs)
    except Exception as err:  # noqa: BLE001 -- reported to the parent, which fails the run
        res_w.send(f"{type(err).__name__}: {err}")
        return
    res_w.send("ready")

    def next_batch(timeout: float) -> tuple[list, bool]:
        try:
            batch = r.recv() if r.poll(timeout) else []
        except (EOFError, OSError):
            return [], True  # the parent is gone: close the files properly
        return ([], True) if batch is None else (batch, False)

    stats = serve(sinks, next_batch, flush_s)
    with contextlib.suppress(OSError, ValueError):
        res_w.send(stats)
