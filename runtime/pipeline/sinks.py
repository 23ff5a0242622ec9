"""Recording sinks fed from the bus on their own thread, so they never slow the robot down.

The MCAP recorder and the Rerun logger are plain bus subscribers (their ``handle(msg)``), and
the replay tool feeds them the same way.  Live, each runs behind a :class:`ThreadedSink`: a bus
tap puts every message into a bounded queue and one worker thread calls ``handle`` and the
periodic ``flush`` (the recorder's 1 s crash window).  The event loop, and in simulation the
lock-step pump, never wait for a sink, and a sink that falls more than ``maxsize`` messages
behind drops (and counts) new messages instead of stalling device I/O.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time

log = logging.getLogger(__name__)
_STOP = object()


class ThreadedSink:
    def __init__(
        self, sink, name: str, maxsize: int = 500_000, flush_period_s: float | None = None
    ) -> None:
        self.sink = sink
        self.name = name
        self.q: queue.Queue = queue.Queue(maxsize=maxsize)
        self.dropped = 0
        self.handled = 0
        self.errors = 0
        self.flush_period_s = flush_period_s
        self._thread = threading.Thread(target=self._loop, name=f"sink-{name}", daemon=True)
        self._thread.start()

    def tap(self, msg) -> None:
        try:
            self.q.put_nowait(msg)
        except queue.Full:
            self.dropped += 1

    def _loop(self) -> None:
        last_flush = time.monotonic()
        flush = getattr(self.sink, "flush", None) if self.flush_period_s else None
        while True:
            try:
                msg = self.q.get(timeout=0.2)
            except queue.Empty:
                msg = None
            if msg is _STOP:
                return
            if msg is not None:
                try:
                    self.sink.handle(msg)
                    self.handled += 1
                except Exception as err:  # noqa: BLE001 -- a bad message must not kill the sink
                    self.errors += 1
                    if self.errors <= 5:
                        log.error("%s sink: %s: %s", self.name, type(msg).__name__, err)
            if flush is not None and time.monotonic() - last_flush >= self.flush_period_s:
                try:
                    flush()
                except Exception as err:  # noqa: BLE001
                    log.error("%s sink flush: %s", self.name, err)
                last_flush = time.monotonic()

    def close(self, timeout: float = 120.0) -> dict:
        """Write everything queued, then close the sink."""
        self.q.put(_STOP)
        self._thread.join(timeout)
        stats = self.sink.close()
        return stats if isinstance(stats, dict) else {}


class ProcessSinks:
    """The recorder and the Rerun logger in a child process, fed over a pipe.

    CDR encoding and Rerun logging are Python work; in a thread they compete with the robot's
    event loop for the GIL, in a child process they run on the other core.  The parent only
    pickles batches of messages (a sender thread does it).  ``specs`` maps a sink name to
    ``(factory, args)``; the child builds each sink with ``factory(*args)`` (a function of this
    module, so it pickles by name) and feeds it every message.

    If the parent is killed (``kill -9``) the pipe reaches EOF and the child still closes the
    files properly: the recording then has everything the parent had sent.  SIGINT/SIGTERM are
    ignored in the child (the parent handles them and closes the pipe).
    """

    def __init__(self, specs: dict, start_timeout_s: float = 120.0) -> None:
        import multiprocessing as mp

        # spawn, not fork: a fork would copy whatever locks other threads (OpenCV's, Rerun's,
        # an earlier run's) hold at that moment.  The child's imports overlap the robot's setup.
        ctx = mp.get_context("spawn")
        r, w = ctx.Pipe(duplex=False)
        res_r, res_w = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(
            target=_child_main, args=(r, w, res_w, specs), name="rctag-sinks", daemon=False
        )
        self.proc.start()
        r.close()
        res_w.close()
        self.conn = w
        self.res = res_r
        self.start_timeout_s = start_timeout_s
        self.error: str | None = None
        self.names = list(specs)
        self.specs = specs
        self.local: dict | None = None  # the fallback: the sinks in this process
        self.q: queue.SimpleQueue = queue.SimpleQueue()
        self.sent = 0
        self.dropped = 0
        self.stats: dict = {}
        self._thread = threading.Thread(target=self._send_loop, name="sinks-sender", daemon=True)
        self._thread.start()

    def tap(self, msg) -> None:
        self.q.put(msg)

    def _wait_ready(self) -> bool:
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

    def _send_loop(self) -> None:
        ok = self._wait_ready()
        if not ok:
            # E.g. a script without the ``if __name__ == "__main__"`` guard cannot spawn: write
            # from this thread instead (nothing is lost: messages waited in the queue).
            log.warning("%s; recording in-process instead", self.error)
            try:
                self.local = {n: f(*a) for n, (f, a) in self.specs.items()}
                self.error = None
            except Exception as err:  # noqa: BLE001
                self.error = f"{self.error}; in-process too: {err}"
        last_flush = time.monotonic()
        while True:
            batch, stop = self._next_batch()
            if batch and self.local is not None:
                for m in batch:
                    for sink in self.local.values():
                        try:
                            sink.handle(m)
                        except Exception:  # noqa: BLE001
                            self.dropped += 1
                if time.monotonic() - last_flush >= 1.0:
                    for sink in self.local.values():
                        if hasattr(sink, "flush"):
                            sink.flush()
                    last_flush = time.monotonic()
            elif batch and not ok:
                self.dropped += len(batch)
            elif batch:
                try:
                    self.conn.send(batch)
                    self.sent += len(batch)
                except (OSError, EOFError, ValueError):
                    self.dropped += len(batch)
            if stop:
                return
            time.sleep(0.005)  # let messages gather: fewer, larger sends

    def _next_batch(self) -> tuple[list, bool]:
        """Up to 512 queued messages, and whether the stop mark came.

        Messages can still be tapped after ``close()`` queued the stop mark (a camera thread
        logging a retry, say), so the mark may sit in the middle of a batch: everything after
        it is dropped, and the loop ends.  Looking only at the batch's last item once left the
        sender waiting forever (and ``close()`` with it)."""
        batch: list = []
        item = self.q.get()
        while True:
            if item is _STOP:
                return batch, True
            batch.append(item)
            if len(batch) >= 512:
                return batch, False
            try:
                item = self.q.get_nowait()
            except queue.Empty:
                return batch, False

    def close(self, timeout: float = 120.0) -> dict:
        self.q.put(_STOP)
        self._thread.join(timeout)
        if self.local is not None:
            self.proc.join(1)
            return {n: (s.close() or {}) for n, s in self.local.items()}
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)
        self.conn.close()
        if self.res.poll(timeout):
            try:
                self.stats = self.res.recv()
            except EOFError:
                self.stats = {}
        self.proc.join(10)
        if self.proc.is_alive():
            self.proc.kill()
        if self.error:
            raise RuntimeError(self.error)
        return self.stats


def make_mcap(path, site, placement, rig, attachments, metadata):
    from runtime.bus import Bus
    from runtime.recording import McapRecorder

    return McapRecorder(
        path, Bus(), site, placement, rig, attachments=attachments, metadata=metadata
    )


def make_rerun(sink, site, placement, rig, save_path=None):
    from runtime.bus import Bus
    from runtime.recording.rerun_logger import RerunLogger

    return RerunLogger(Bus(), sink, site, placement, rig, save_path=save_path)


def make_foxglove(host, port, site, placement, rig, metadata):
    from runtime.recording.foxglove_live import make_live_recorder

    return make_live_recorder(host, port, site, placement, rig, metadata)


def _child_main(r, w, res_w, specs) -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    w.close()  # so the pipe reaches EOF when the parent dies
    sinks = {}
    try:
        for name, (factory, args) in specs.items():
            sinks[name] = factory(*args)
    except Exception as err:  # noqa: BLE001 -- reported to the parent, which fails the run
        res_w.send(f"{type(err).__name__}: {err}")
        return
    res_w.send("ready")
    errors = {name: 0 for name in sinks}
    last_flush = time.monotonic()
    try:
        while True:
            try:
                batch = r.recv() if r.poll(0.25) else []
            except (EOFError, OSError):
                break
            if batch is None:
                break
            for m in batch:
                for name, s in sinks.items():
                    try:
                        s.handle(m)
                    except Exception:  # noqa: BLE001 -- one bad message must not lose the rest
                        errors[name] += 1
            now = time.monotonic()
            if now - last_flush >= 1.0:  # the recorder's crash window
                for s in sinks.values():
                    flush = getattr(s, "flush", None)
                    if flush is not None and getattr(s, "_dirty", True):
                        flush()
                last_flush = now
    finally:
        stats = {}
        for name, s in sinks.items():
            try:
                st = s.close()
                stats[name] = st if isinstance(st, dict) else {}
            except Exception as err:  # noqa: BLE001
                stats[name] = {"error": str(err)}
            stats[name]["handle_errors"] = errors[name]
        with contextlib.suppress(OSError, ValueError):
            res_w.send(stats)
