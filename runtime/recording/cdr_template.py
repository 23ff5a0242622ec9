"""CDR by patching: the bytes of a message whose changing fields are all fixed-size numbers.

The gyro's two topics (``/imu`` and ``/gyro/raw``, 100 Hz each) are two thirds of a run's MCAP
messages.  Every field of them is either the same in each message (frame ids, covariances, zero
vectors) or a number at a fixed place in the CDR bytes (the stamp, the rate, the counter), so
their bytes are encoded once and then only those numbers are written into a copy
(``struct.pack_into``) instead of building the message's dict and encoding it field by field.

:class:`CdrTemplate` finds where each number goes by encoding probe messages through the
ordinary encoder, and checks itself against that encoder on construction: the bytes are the
same, byte for byte (a template that does not reproduce them is refused, and the caller keeps
the ordinary path).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence

# probe values: each must change the bytes of the field (from the zeros) and fit its type
_PROBES = {
    "<i": (0x1B2C3D4E, -0x2A3B4C5D),
    "<I": (0x9E3779B1, 0x7F4A7C15),
    "<d": (1234.5678, -98.7),
    "<B": (0xA5, 0x5A),
    "?": (True,),
}
# values of the self-check, unlike the probes (k = 1, 2)
_CHECK = {
    "<i": lambda k: -123456 * k,
    "<I": lambda k: 3_000_000_007 + k,
    "<d": lambda k: -7.25 * k,
    "<B": lambda k: 200 + k,
    "?": lambda k: k == 1,
}


class CdrTemplate:
    """``encode(*values) -> bytes``, the same bytes as ``encoder(build(*values))``.

    ``build(*values)`` makes the message dict; ``formats`` gives each value's CDR type as a
    little-endian ``struct`` format (``"<i"`` int32, ``"<I"`` uint32, ``"<d"`` float64,
    ``"<B"`` uint8, ``"?"`` bool).  Every
    value must land in the bytes unchanged (no arithmetic on it in ``build``) at one place."""

    def __init__(self, encoder: Callable[[dict], bytes], build: Callable, formats: Sequence[str]):
        self.formats = tuple(formats)
        for f in self.formats:
            if f not in _PROBES:
                raise ValueError(f"unsupported field format {f!r}")
        zeros = [0.0 if f == "<d" else 0 for f in self.formats]
        self._base = encoder(build(*zeros))
        self._slots: list[tuple[struct.Struct, int]] = []
        for i, f in enumerate(self.formats):
            st = struct.Struct(f)
            offsets = None
            for probe in _PROBES[f]:
                vals = list(zeros)
                vals[i] = probe
                data = encoder(build(*vals))
                if len(data) != len(self._base):
                    raise ValueError(f"field {i} changes the message's length")
                found = self._places(data, st, probe)
                offsets = found if offsets is None else offsets & found
            if offsets is None or len(offsets) != 1:
                raise ValueError(f"field {i} is not at one fixed place in the bytes")
            self._slots.append((st, offsets.pop()))
        # the self-check: two value sets unlike the probes, all fields at once
        for k in (1, 2):
            vals = [_CHECK[f](k) for f in self.formats]
            if self.encode(*vals) != encoder(build(*vals)):
                raise ValueError("the patched bytes differ from the encoder's")

    def _places(self, data: bytes, st: struct.Struct, probe) -> set[int]:
        """Where the probe's packed bytes can be: windows covering every changed byte."""
        diff = [k for k in range(len(data)) if data[k] != self._base[k]]
        if not diff or diff[-1] - diff[0] >= st.size:
            return set()
        packed = st.pack(probe)
        lo, hi = max(0, diff[-1] - st.size + 1), diff[0]
        return {k for k in range(lo, hi + 1) if data[k : k + st.size] == packed}

    def encode(self, *values) -> bytes:
        buf = bytearray(self._base)
        for (st, off), v in zip(self._slots, values):
            st.pack_into(buf, off, v)
        return bytes(buf)


__all__ = ["CdrTemplate"]
