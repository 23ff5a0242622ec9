"""A pyserial port that counts its bytes and reconnects after a disconnect.

The same class opens a USB-serial adapter on the robot and a pseudo-terminal of the simulator:
``serial.Serial(path, baud, timeout=0)``.  The counters (``bytes_read``, ``bytes_written``) are
instrumentation only: the simulator's lock-step pump compares them with the simulator's own
counters to know when every byte has crossed the pty.  Nothing else passes between the two.

Reads never block (``timeout=0``): drivers call :meth:`read_available` from an event-loop reader
callback on hardware, or from the pump in simulation.  A read or write error marks the port
``connected = False``; :meth:`reopen` tries again and the driver bounds the attempts.
"""

from __future__ import annotations

import contextlib
import logging

import serial

log = logging.getLogger(__name__)

MAX_READ = 65536


class CountingSerial:
    def __init__(self, path: str, baudrate: int, name: str = "serial") -> None:
        self.path = str(path)
        self.baudrate = int(baudrate)
        self.name = name
        self.ser: serial.Serial | None = None
        self.bytes_read = 0
        self.bytes_written = 0
        self.errors = 0
        self.reconnects = 0
        self.generation = 0  # bumps on every (re)open so the pump can rebase its counters
        self.last_error: str = ""
        # Hardware mode registers the fd with the event loop on every (re)open: see
        # runtime.platform.hardware.  Called as on_open(fd) / on_close(fd).
        self.on_open: list = []
        self.on_close: list = []

    @property
    def connected(self) -> bool:
        return self.ser is not None

    def open(self) -> None:
        """Open the port (raises ``serial.SerialException`` / ``OSError`` if it is not there)."""
        self.close()
        # exclusive=True: a second program on the same adapter would corrupt both streams.
        self.ser = serial.Serial(
            self.path, self.baudrate, timeout=0, write_timeout=1.0, exclusive=True
        )
        self.generation += 1
        for fn in self.on_open:
            fn(self.ser.fileno())

    def reopen(self) -> bool:
        try:
            self.open()
        except (serial.SerialException, OSError, ValueError) as err:
            self.last_error = str(err)
            return False
        self.reconnects += 1
        return True

    def close(self) -> None:
        if self.ser is not None:
            for fn in self.on_close:
                with contextlib.suppress(Exception):
                    fn(self.ser.fileno())
            with contextlib.suppress(serial.SerialException, OSError):
                self.ser.close()
            self.ser = None

    def fileno(self) -> int:
        assert self.ser is not None
        return self.ser.fileno()

    def in_waiting(self) -> int:
        if self.ser is None:
            return 0
        try:
            return self.ser.in_waiting
        except (serial.SerialException, OSError) as err:
            self._lost(err)
            return 0

    def read_available(self) -> bytes:
        """Every byte waiting now (possibly none); b"" and ``connected = False`` on an error."""
        if self.ser is None:
            return b""
        try:
            n = self.ser.in_waiting
            data = self.ser.read(min(n, MAX_READ)) if n else b""
        except (serial.SerialException, OSError, TypeError) as err:
            # TypeError: pyserial raises it from read() when the fd was closed under it.
            self._lost(err)
            return b""
        self.bytes_read += len(data)
        return data

    def write(self, data: bytes) -> bool:
        if self.ser is None:
            return False
        try:
            n = self.ser.write(data)
        except (serial.SerialException, OSError) as err:
            self._lost(err)
            return False
        self.bytes_written += int(n or 0)
        return True

    def _lost(self, err: Exception) -> None:
        self.errors += 1
        self.last_error = str(err)
        log.warning("%s: %s lost: %s", self.name, self.path, err)
        self.close()
