"""A device's serial port as a pseudo-terminal, with a stable path and byte counters.

The device side holds the pty *master*; clients open the *slave* by path with pyserial, exactly
as they open ``/dev/ttyUSB0``.  The path clients should use is a symlink in a private directory
(like ``/dev/serial/by-id/...``): on a simulated unplug the master is closed (the client's reads
fail) and the link disappears; on re-plug a NEW pty is made and the link re-pointed atomically,
so a client that reopens the same path finds the new device.

* The slave side is put in raw mode (``tty.setraw``) before we close our copy of it, so the
  line discipline never cooks the binary OI bytes even before pyserial configures it.
* Whether a client has the port open is read from the master: with no slave open it polls as
  POLLHUP.  This stands in for DTR (a pty has none) -- see :mod:`runtime.sim.gyro_emulator`.
* ``bytes_emitted`` counts bytes actually written to the master (garbage included, dropped bytes
  and bytes written while no client is attached excluded); ``bytes_consumed`` counts bytes read
  from the master.  The runtime's lockstep pump compares them with its own serial counters.
"""

from __future__ import annotations

import contextlib
import errno
import os
import pty
import select
import tty
from pathlib import Path

import numpy as np

from runtime.sim.config import PortFaults

MAX_READ = 1 << 16


class PtyPort:
    def __init__(
        self,
        link_path: str | Path,
        faults: PortFaults | None = None,
        rng: np.random.Generator | None = None,
    ):
        self.link_path = Path(link_path)
        self.faults = faults or PortFaults()
        self.rng = rng or np.random.default_rng(0)
        self.master: int | None = None
        self.device: str | None = None
        self.bytes_emitted = 0
        self.bytes_consumed = 0
        self.bytes_dropped = 0
        self.garbage_bytes = 0
        self.client_open = False
        self._readable = False
        self.generation = 0  # increments on every (re)connect
        self._poll: select.poll | None = None
        self._pending = bytearray()
        self.connect()

    @property
    def connected(self) -> bool:
        """True while the device is "plugged in" (the pty exists)."""
        return self.master is not None

    @property
    def path(self) -> str:
        return str(self.link_path)

    def connect(self) -> None:
        if self.master is not None:
            return
        master, slave = pty.openpty()
        tty.setraw(slave)
        self.device = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)
        self.master = master
        self._poll = select.poll()
        self._poll.register(master, select.POLLIN)
        self.client_open = False
        self.generation += 1
        tmp = self.link_path.with_name(self.link_path.name + ".new")
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        os.symlink(self.device, tmp)
        os.replace(tmp, self.link_path)  # atomic re-point

    def disconnect(self) -> None:
        """Unplug: close the master (the client sees EIO) and remove the link."""
        if self.master is None:
            return
        with contextlib.suppress(FileNotFoundError):
            self.link_path.unlink()
        self._pending.clear()
        os.close(self.master)
        self.master = None
        self._poll = None
        self.client_open = False

    def close(self) -> None:
        self.disconnect()

    def check_client(self) -> bool:
        """Update and return ``client_open`` (no slave open -> POLLHUP on the master)."""
        if self._poll is None:
            self.client_open = False
            self._readable = False
            return False
        ev = self._poll.poll(0)
        mask = 0
        for _, e in ev:
            mask |= e
        self.client_open = not (mask & select.POLLHUP)
        self._readable = bool(mask & select.POLLIN) and self.client_open
        return self.client_open

    def read_available(self) -> bytes:
        """All bytes the client has written so far (non-blocking).

        Uses the readiness seen by the last :meth:`check_client` to skip a useless read.
        """
        if self.master is None or not self._readable:
            return b""
        self._readable = False
        chunks = []
        while True:
            try:
                data = os.read(self.master, MAX_READ)
            except BlockingIOError:
                break
            except OSError as err:
                if err.errno == errno.EIO:  # no client attached
                    break
                raise
            if not data:
                break
            chunks.append(data)
        out = b"".join(chunks)
        self.bytes_consumed += len(out)
        return out

    def send(self, data: bytes) -> None:
        """Queue device bytes (after the fault filter); :meth:`flush` writes them.

        Queuing per tick and writing once per ``SimRobot.step`` keeps the costly pty writes
        few; the fault filter still acts per tick, so results don't depend on the step size.
        Bytes sent while no client has the port open are lost, like on a real wire.
        """
        if not data or self.master is None or not self.client_open:
            return
        self._pending += self._inject(data)

    def flush(self) -> int:
        data = bytes(self._pending)
        self._pending.clear()
        return self._write_now(data)

    def write(self, data: bytes) -> int:
        """Send device bytes through the fault filter now; returns bytes written."""
        if not data or self.master is None or not self.client_open:
            return 0
        self.flush()
        return self._write_now(self._inject(data))

    def _write_now(self, data: bytes) -> int:
        if not data or self.master is None:
            return 0
        written = 0
        while written < len(data):
            try:
                n = os.write(self.master, data[written:])
            except BlockingIOError:
                break  # the client is not reading: the UART would overrun too
            except OSError as err:
                if err.errno == errno.EIO:
                    break
                raise
            written += n
        self.bytes_emitted += written
        self.bytes_dropped += len(data) - written
        return written

    def _inject(self, data: bytes) -> bytes:
        f = self.faults
        if f.drop_prob > 0.0:
            keep = self.rng.random(len(data)) >= f.drop_prob
            self.bytes_dropped += int(len(data) - keep.sum())
            data = bytes(np.frombuffer(data, dtype=np.uint8)[keep])
        if f.garbage_prob > 0.0 and self.rng.random() < f.garbage_prob:
            n = int(self.rng.integers(1, f.garbage_max_bytes + 1))
            junk = self.rng.integers(0, 256, n, dtype=np.uint8).tobytes()
            at = int(self.rng.integers(0, len(data) + 1))
            data = data[:at] + junk + data[at:]
            self.garbage_bytes += n
        return data


__all__ = ["PtyPort"]
