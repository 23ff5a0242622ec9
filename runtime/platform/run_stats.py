"""The run's counters and timings for the run summary, collected as the run goes.

:class:`RunStats` is a tap on the bus (it sees every message published, in order) and hears the
two moments of the run loop (:meth:`RunStats.loop_started`, :meth:`RunStats.loop_ended`).  What
the bus carries is counted from the messages: everything published, the Create's sensor frames,
the gyro's samples, the frame-to-detection latencies and the filter's own step times.  What never
crosses the bus (bytes the parser skipped, reconnects, watchdog trips, camera failures, the
detector's and encoder's times measured in the worker threads) is read from the devices' public
counters at the end, in :meth:`RunStats.counters` and :meth:`RunStats.timings`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import numpy as np

from runtime.messages import CreateSensors, FilterEstimate, GyroSample, TagDetections

FILTER_STAGES = ("predict", "update", "resample", "estimate")


def median_ms(xs) -> float | None:
    """The median of durations in seconds, in milliseconds (None for no durations)."""
    return round(float(np.median(xs)) * 1000.0, 3) if len(xs) else None


class RunStats:
    def __init__(
        self,
        wall0: float | None = None,
        wall: Callable[[], float] = time.perf_counter,
        cpu: Callable[[], float] = time.process_time,
    ) -> None:
        self._wall, self._cpu = wall, cpu
        self.wall0 = wall() if wall0 is None else wall0  # the run's start (before any setup)
        self.published = 0
        self.create_frames = 0
        self.gyro_samples = 0
        self.latency_s: list[float] = []  # capture to detection, per frame (wall clock)
        self.filter_ms: dict[str, list[float]] = {k: [] for k in FILTER_STAGES}
        self._loop = None  # (wall, cpu) when the run loop started
        self._loop_end = None
        self.filter_calls: dict[str, int] = {k: 0 for k in FILTER_STAGES}
        self._thread_cpu = [0.0, 0.0]  # the event loop thread's CPU time at loop start / end

    # -- events --------------------------------------------------------------------------------
    def tap(self, msg) -> None:
        """A bus tap: called with every message published."""
        self.published += 1
        if isinstance(msg, CreateSensors):
            self.create_frames += 1
        elif isinstance(msg, GyroSample):
            self.gyro_samples += 1
        elif isinstance(msg, TagDetections):
            self.latency_s.append(msg.latency_s)
        elif isinstance(msg, FilterEstimate):
            for key in FILTER_STAGES:
                if key in msg.timing_ms:
                    self.filter_ms[key].append(msg.timing_ms[key])
                    self.filter_calls[key] += 1

    def loop_started(self) -> None:
        self._loop = (self._wall(), self._cpu())
        self._thread_cpu[0] = time.thread_time()  # called on the event loop's thread

    def loop_ended(self) -> None:
        self._loop_end = (self._wall(), self._cpu())
        self._thread_cpu[1] = time.thread_time()

    def stages(self, observer, cameras: Iterable, pump=None, sinks=None) -> dict:
        """Where the run's time went, stage by stage (seconds, summed over the run): wall time
        and, where a stage runs on a thread of its own, that thread's CPU time.

        ``render`` is the simulator's cameras (ray casting, noise, the MJPG round trip, of which
        ``jpeg``), ``detect``/``encode`` the worker pool's detector and JPEG encoder, ``filter``
        the filter's own step times (from the estimates on the bus, with the call counts),
        ``pump`` the lock-step pump's phases (simulator step incl. the pty writes, serial
        reads, settling = the runtime's own work and waiting for detection jobs),
        ``event_loop_cpu_s`` the CPU time of the event loop's thread (pump, drivers, filter,
        navigation), ``snapshots_wall_s`` the wall time the run waited for its snapshots (the
        cameras' frames and their detection), ``sinks_sender_cpu_s`` the thread that hands
        messages to the recorder."""
        cameras = list(cameras)
        read_s = [x for c in cameras for x in getattr(c, "read_s", ())]
        out: dict = {
            "render_wall_s": round(float(sum(read_s)), 3),
            "render_cpu_s": round(sum(getattr(c, "read_cpu_s", 0.0) for c in cameras), 3),
            "render_ms_median": median_ms(read_s),
            "jpeg_wall_s": round(sum(getattr(c, "jpeg_s", 0.0) for c in cameras), 3),
            "detect_wall_s": round(float(sum(observer.detect_s)), 3),
            "encode_wall_s": round(float(sum(observer.encode_s)), 3),
            "encoded_frames": len(observer.encode_s),
            "detect_and_encode_cpu_s": round(getattr(observer, "work_cpu_s", 0.0), 3),
            "filter_s": {k: round(float(sum(v)) / 1000.0, 3) for k, v in self.filter_ms.items()},
            "filter_calls": dict(self.filter_calls),
            "event_loop_cpu_s": round(self._thread_cpu[1] - self._thread_cpu[0], 3),
            # the run loop waits for these: render and detection of every snapshot, end to end
            "snapshots_wall_s": round(getattr(observer, "snapshot_wall_s", 0.0), 3),
        }
        if pump is not None:
            ps = pump.stats
            out["pump_wall_s"] = {
                "simulator_step": round(ps.step_s, 3),
                "serial_read": round(ps.drain_s, 3),
                "settle": round(ps.settle_s, 3),
            }
            out["pump_counts"] = {
                "ticks": ps.ticks,
                "steps": ps.steps,
                "settle_iterations": ps.settle_iterations,
                "drain_waits": ps.drain_waits,
            }
        if sinks is not None:
            sender = sum(getattr(t, "sender_cpu_s", 0.0) for t in sinks.threads)
            out["sinks_sender_cpu_s"] = round(sender, 3)
            out["sinks_cpu_s"] = {
                name: st.get("cpu_s")
                for name, st in sinks.stats.items()
                if isinstance(st, dict) and "cpu_s" in st
            }
        return out

    # -- figures -------------------------------------------------------------------------------
    def wall_s(self) -> float:
        """Wall seconds since the run started, setup and shutdown included."""
        return self._wall() - self.wall0

    def loop_wall_s(self) -> float:
        """Wall seconds of the run loop (up to now if it has not ended)."""
        end = self._loop_end[0] if self._loop_end is not None else self._wall()
        return end - self._loop[0]

    def counters(self, create, gyro, watchdog, observer, cameras: Iterable) -> dict:
        cameras = list(cameras)
        return {
            "create_frames": self.create_frames,
            "create_corrupt_frames": create.corrupt_frames,
            "create_skipped_bytes": create.parser.stats.skipped_bytes,
            "create_reconnects": create.port.reconnects,
            "create_polling": create.polling,
            "create_restarts": create.restarts,
            "create_blind_refusals": create.blind_refusals,
            "gyro_samples": self.gyro_samples,
            "gyro_bad_lines": gyro.errors if gyro else 0,
            "gyro_reconnects": gyro.port.reconnects if gyro else 0,
            "watchdog_trips": watchdog.trips,
            "snapshots": observer.snapshots,
            "frames": sum(c.frames for c in cameras),
            "camera_failures": {c.index: c.failures for c in cameras if c.failures},
            "camera_reopens": {c.index: c.reopens for c in cameras if c.reopens},
            "bus_published": self.published,
        }

    def timings(self, observer, scheduler: dict) -> dict:
        """Wall and CPU times of the run, medians of the per-step times, then ``scheduler``'s
        figures (the platform's :meth:`~runtime.platform.base.Platform.timings`)."""
        cpu_end = self._loop_end[1] if self._loop_end is not None else self._cpu()
        out = {
            "startup_s": round(self._loop[0] - self.wall0, 3),
            "run_wall_s": round(self.loop_wall_s(), 3),
            # CPU seconds of this process (all its threads) in the run loop: what the run costs
            # independently of how busy the machine is.
            "run_cpu_s": round(cpu_end - self._loop[1], 3),
            "detect_ms_median": median_ms(observer.detect_s),
            "encode_ms_median": median_ms(observer.encode_s),
            "frame_to_detection_ms_median": median_ms(self.latency_s),
        }
        for key, xs in self.filter_ms.items():
            if xs:
                out[f"filter_{key}_ms_median"] = round(float(np.median(xs)), 3)
        out.update(scheduler)
        return out
