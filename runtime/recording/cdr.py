"""Fast CDR (XCDR1, little-endian — what ROS 2 and rosbag2 write) encoders and decoders,
compiled once per type from the ``.msg`` texts in :mod:`runtime.recording.ros2_msgs`.

Why not just ``mcap_ros2``'s dynamic codec: it walks the parsed definition and calls
``struct.pack`` once per scalar *and per array element*, about 0.6 ms for one
``nav_msgs/Odometry`` (72 covariance doubles).  At the Create's 67 Hz odometry, 100 Hz gyro and
five cameras that is a large share of the event loop on hardware, and it would cap the
simulator far below the ≥ 30× real-time goal.  Here each field is one precompiled step and each
numeric array is a single ``struct.pack``/``unpack_from``, ~20–50× faster.

Output is byte-for-byte what ``mcap_ros2`` writes (the tests re-encode every message of a
recording with ``mcap_ros2`` and compare), decoding is checked against ``mcap_ros2``'s decoder
too.  Semantics follow ``mcap_ros2``: a missing field takes the definition's default (or 0 / ""
/ False), fixed-size arrays are padded or truncated, ``uint8[]`` accepts ``bytes``.

The reader gets the decoders through :class:`DecoderFactory`, ``mcap``'s extension point for
message decoding, in front of ``mcap_ros2``'s.

Decoded messages are :class:`types.SimpleNamespace` objects with the field names as attributes
(``uint8[]`` as ``bytes``, other arrays as lists), like ``mcap_ros2``'s generated classes.
"""

from __future__ import annotations

import struct
from types import SimpleNamespace

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.records import Schema

from runtime.recording.ros2_msgs import DEFINITIONS, schema_text, short_type

_PRIM = {
    "bool": ("?", 1),
    "byte": ("B", 1),
    "char": ("b", 1),
    "int8": ("b", 1),
    "uint8": ("B", 1),
    "int16": ("h", 2),
    "uint16": ("H", 2),
    "int32": ("i", 4),
    "uint32": ("I", 4),
    "int64": ("q", 8),
    "uint64": ("Q", 8),
    "float32": ("f", 4),
    "float64": ("d", 8),
}
_U32 = struct.Struct("<I")
HEADER = b"\x00\x01\x00\x00"


class CdrError(ValueError):
    pass


def _parse(name: str) -> list[tuple[str, str, int | None, str, object]]:
    """Fields of ``name``: (type, kind, array_len, field_name, default); kind ∈ scalar|fixed|seq."""
    pkg = name.split("/")[0]
    out = []
    for raw in DEFINITIONS[name].splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if "=" in parts[1] or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # constant
        ftype, fname = parts[0], parts[1]
        default = " ".join(parts[2:]) if len(parts) > 2 else None
        kind, n = "scalar", None
        if "[" in ftype:
            ftype, arr = ftype[: ftype.index("[")], ftype[ftype.index("[") + 1 : -1]
            if arr and not arr.startswith("<="):
                kind, n = "fixed", int(arr)
            else:
                kind = "seq"
        if ftype not in _PRIM and ftype not in ("string", "wstring"):
            ftype = ftype if "/" in ftype else f"{pkg}/{ftype}"
            ftype = short_type(ftype)
        if default is not None and ftype in _PRIM:
            default = float(default) if ftype.startswith("float") else int(default)
        out.append((ftype, kind, n, fname, default))
    return out


def _zero(ftype: str, default):
    if default is not None:
        return default
    if ftype in ("string", "wstring"):
        return ""
    if ftype == "bool":
        return False
    return 0.0 if ftype.startswith("float") else 0


# --- encoding ---------------------------------------------------------------------------------
class _Out:
    __slots__ = ("b",)

    def __init__(self) -> None:
        self.b = bytearray(HEADER)

    def align(self, n: int) -> None:
        pad = (-(len(self.b) - 4)) % n
        if pad:
            self.b += b"\x00" * pad


def _string(out: _Out, s) -> None:
    data = str(s).encode("utf-8") + b"\x00"
    out.align(4)
    out.b += _U32.pack(len(data))
    out.b += data


_ENCODERS: dict[str, object] = {}


_leaf_types: dict[tuple[str, tuple], tuple[str, str, int | None]] = {}


def _leaves(name: str, prefix: tuple = (), root: str | None = None) -> list[tuple]:
    """Flatten ``name`` into leaves in wire order; nested non-array structs are inlined so that
    consecutive primitives form one run packed by a single ``struct.pack``."""
    out = []
    for ftype, kind, n, fname, default in _parse(name):
        path = (*prefix, fname)
        zero = _zero(ftype, default)
        if ftype in _PRIM and kind in ("scalar", "fixed"):
            fmt, size = _PRIM[ftype]
            out.append(("prim", path, fmt, size, n if kind == "fixed" else None, zero))
        elif ftype not in _PRIM and ftype not in ("string", "wstring") and kind == "scalar":
            out.extend(_leaves(ftype, path, root or name))
        else:
            out.append(("dyn", path, _dyn_step(ftype, kind, n, zero)))
            _leaf_types[(root or name, path)] = (ftype, kind, n)
    if not out:  # an empty message gets one uint8 in CDR (as rosidl does)
        out.append(("prim", (), "B", 1, None, 0))
    return out


def _lookup(msg, path):
    for p in path:
        if msg is None:
            return None
        msg = msg.get(p) if isinstance(msg, dict) else getattr(msg, p, None)
    return msg


def _getter(path: tuple):
    """``msg -> value at path``: direct nested indexing for dicts, else :func:`_lookup`."""
    namespace: dict = {}
    acc = "m" + "".join(f"[{p!r}]" for p in path)
    exec(f"def direct(m):\n    return {acc}\n", namespace)  # noqa: S102
    direct = namespace["direct"]

    def get(msg):
        try:
            return direct(msg)
        except (KeyError, TypeError, IndexError):
            return _lookup(msg, path)

    return get


def _dyn_step(ftype: str, kind: str, n: int | None, zero):
    """Encoder step ``(out, value)`` for strings, sequences and arrays of structs."""
    if ftype in _PRIM:  # a primitive sequence
        fmt, size = _PRIM[ftype]

        def step(out, v):
            if v is None:
                v = ()
            out.align(4)
            out.b += _U32.pack(len(v))
            if not len(v):
                return
            if fmt == "B" and isinstance(v, bytes | bytearray | memoryview):
                out.b += v
                return
            out.align(size)
            if hasattr(v, "dtype") and hasattr(v, "astype"):  # a numpy array: one copy in C
                out.b += v.reshape(-1).astype("<" + fmt, copy=False).tobytes()
                return
            out.b += struct.pack(f"<{len(v)}{fmt}", *[zero if x is None else x for x in v])

        return step
    if ftype in ("string", "wstring"):
        if kind == "scalar":
            return lambda out, v: _string(out, zero if v is None else v)

        def step(out, v):
            v = list(v or ())
            if kind == "fixed":
                v = (v + [""] * n)[:n]
            else:
                out.align(4)
                out.b += _U32.pack(len(v))
            for x in v:
                _string(out, x)

        return step

    def step(out, v):  # array of structs
        v = list(v or ())
        if kind == "fixed":
            v = (v + [{}] * n)[:n]
        else:
            out.align(4)
            out.b += _U32.pack(len(v))
        enc = _encoder(ftype)
        for item in v:
            enc(out, {} if item is None else item)

    return step


def _run_step(leaves: list[tuple]):
    """One ``struct.pack`` for a run of primitives; the padding depends on where the run starts
    (mod 8), so one Struct per start offset is built on first use."""
    structs: dict[int, struct.Struct] = {}

    def build(mis: int) -> struct.Struct:
        fmt, off = "<", mis
        for _, _, f, size, n, _ in leaves:
            pad = (-off) % size
            fmt += f"{pad}x" if pad else ""
            cnt = 1 if n is None else n
            fmt += f"{cnt}{f}"
            off += pad + cnt * size
        st = structs[mis] = struct.Struct(fmt)
        return st

    getters = []
    for _, path, f, _size, n, zero in leaves:
        conv = bool if f == "?" else (float if f in "fd" else int)
        if n is None:

            def g(msg, vals, path=path, zero=zero, conv=conv):
                v = _lookup(msg, path) if path else None
                vals.append(zero if v is None else conv(v))

        else:

            def g(msg, vals, path=path, zero=zero, n=n, conv=conv):
                v = _lookup(msg, path)
                v = [] if v is None else [zero if x is None else conv(x) for x in list(v)[:n]]
                if len(v) < n:
                    v += [zero] * (n - len(v))
                vals.extend(v)

        getters.append(g)

    # The fast path: one generated expression gathering every value of the run from nested
    # dicts, e.g. ``(m["pose"]["position"]["x"], ..., *m["covariance"])``.  Anything unusual (a
    # missing key, an object instead of a dict, a None, an array of the wrong length, a value
    # of the wrong type) raises, and the general per-leaf path above handles it.
    parts = []
    for _, path, _f, _size, n, _zero in leaves:
        acc = "m" + "".join(f"[{p!r}]" for p in path) if path else "0"
        parts.append(f"*{acc}" if n is not None else acc)
    namespace: dict = {}
    exec(f"def gather(m):\n    return ({', '.join(parts)},)\n", namespace)  # noqa: S102
    gather = namespace["gather"]

    def step(out, msg):
        mis = (len(out.b) - 4) % 8
        st = structs.get(mis) or build(mis)
        try:
            out.b += st.pack(*gather(msg))
            return
        except (KeyError, TypeError, IndexError, struct.error):
            pass
        vals: list = []
        for g in getters:
            g(msg, vals)
        out.b += st.pack(*vals)

    return step


def _build_encoder(name: str):
    steps = []
    run: list[tuple] = []
    for leaf in _leaves(name):
        if leaf[0] == "prim":
            run.append(leaf)
            continue
        if run:
            steps.append(_run_step(run))
            run = []
        get, dyn = _getter(leaf[1]), leaf[2]
        steps.append(lambda out, msg, get=get, dyn=dyn: dyn(out, get(msg)))
    if run:
        steps.append(_run_step(run))

    def encode_into(out: _Out, msg) -> None:
        for s in steps:
            s(out, msg)

    return encode_into


def _encoder(name: str):
    enc = _ENCODERS.get(name)
    if enc is None:
        enc = _ENCODERS[name] = _build_encoder(name)
    return enc


def encoder(type_name: str):
    """``msg -> bytes`` (``msg``: dict or object) for ``pkg/Type`` or ``pkg/msg/Type``."""
    enc = _encoder(short_type(type_name))

    def encode(msg) -> bytes:
        out = _Out()
        enc(out, msg)
        return bytes(out.b)

    return encode


# --- decoding ---------------------------------------------------------------------------------
_DECODERS: dict[str, object] = {}


def _read_str(buf, pos):
    pos += (-(pos - 4)) % 4
    (cnt,) = _U32.unpack_from(buf, pos)
    pos += 4
    if pos + cnt > len(buf):
        raise CdrError("string runs past the end")
    end = pos + cnt
    if cnt and buf[end - 1] == 0:  # the terminating NUL
        return str(buf[pos : end - 1], "utf-8", "replace"), end
    return str(buf[pos:end], "utf-8", "replace"), end


def _count(buf, pos):
    pos += (-(pos - 4)) % 4
    (cnt,) = _U32.unpack_from(buf, pos)
    if cnt > len(buf):
        raise CdrError("sequence longer than the message")
    return cnt, pos + 4


def _dyn_decoder(ftype: str, kind: str, n: int | None):
    """Decoder step ``(buf, pos) -> (value, pos)`` for strings, sequences, arrays of structs."""
    if ftype in _PRIM:  # a primitive sequence
        fmt, size = _PRIM[ftype]

        def step(buf, pos):
            cnt, pos = _count(buf, pos)
            if fmt == "B":
                if pos + cnt > len(buf):
                    raise CdrError("byte array runs past the end")
                return bytes(buf[pos : pos + cnt]), pos + cnt
            if cnt == 0:
                return [], pos
            pos += (-(pos - 4)) % size
            if pos + cnt * size > len(buf):
                raise CdrError("array runs past the end")
            return list(struct.unpack_from(f"<{cnt}{fmt}", buf, pos)), pos + cnt * size

        return step
    if ftype in ("string", "wstring"):
        if kind == "scalar":
            return _read_str

        def step(buf, pos):
            cnt, pos = (n, pos) if kind == "fixed" else _count(buf, pos)
            out = []
            for _ in range(cnt):
                v, pos = _read_str(buf, pos)
                out.append(v)
            return out, pos

        return step

    def step(buf, pos):  # array of structs
        cnt, pos = (n, pos) if kind == "fixed" else _count(buf, pos)
        dec = _decoder(ftype)
        out = []
        for _ in range(cnt):
            v, pos = dec(buf, pos)
            out.append(v)
        return out, pos

    return step


def _run_structs(leaves: list[tuple]):
    """``mis -> Struct`` for a run of primitives starting at offset ``mis`` (mod 8)."""
    cache: dict[int, struct.Struct] = {}

    def get(mis: int) -> struct.Struct:
        st = cache.get(mis)
        if st is None:
            fmt, off = "<", mis
            for _, _, f, size, n, _ in leaves:
                pad = (-off) % size
                cnt = 1 if n is None else n
                fmt += (f"{pad}x" if pad else "") + f"{cnt}{f}"
                off += pad + cnt * size
            st = cache[mis] = struct.Struct(fmt)
        return st

    return get


def _build_decoder(name: str):
    """Generate ``decode_at(buf, pos) -> (SimpleNamespace, pos)`` for ``name``: one
    ``unpack_from`` per run of primitives, then the nested namespaces built in one expression."""
    leaves = _leaves(name)
    if leaves == [("prim", (), "B", 1, None, 0)]:  # an empty message

        def empty(buf, pos):
            if pos + 1 > len(buf):
                raise CdrError("message is cut short")
            return SimpleNamespace(), pos + 1

        return empty
    env: dict = {"NS": SimpleNamespace}
    lines = ["def decode_at(buf, pos):"]
    tree: dict = {}  # nested field name -> expression, in wire order

    def put(path, expr):
        node = tree
        for p in path[:-1]:
            node = node.setdefault(p, {})
        node[path[-1]] = expr

    run: list[tuple] = []
    k = 0

    def flush_run():
        nonlocal k
        if not run:
            return
        env[f"S{k}"] = _run_structs(list(run))
        lines.append(f"    st = S{k}((pos - 4) % 8)")
        lines.append(f"    r{k} = st.unpack_from(buf, pos)")
        lines.append("    pos += st.size")
        i = 0
        for _, path, f, _size, n, _ in run:
            if n is None:
                put(path, f"r{k}[{i}]")
                i += 1
            else:
                conv = "bytes" if f == "B" else "list"
                put(path, f"{conv}(r{k}[{i}:{i + n}])")
                i += n
        run.clear()
        k += 1

    for leaf in leaves:
        if leaf[0] == "prim":
            run.append(leaf)
            continue
        flush_run()
        path = leaf[1]
        ftype, kind, n = _leaf_types[(name, path)]
        env[f"D{k}"] = _dyn_decoder(ftype, kind, n)
        lines.append(f"    d{k}, pos = D{k}(buf, pos)")
        put(path, f"d{k}")
        k += 1
    flush_run()

    def render(node) -> str:
        if isinstance(node, str):
            return node
        return "NS(" + ", ".join(f"{f}={render(v)}" for f, v in node.items()) + ")"

    lines.append(f"    return {render(tree)}, pos")
    exec("\n".join(lines) + "\n", env)  # noqa: S102
    return env["decode_at"]


def _decoder(name: str):
    dec = _DECODERS.get(name)
    if dec is None:
        dec = _DECODERS[name] = _build_decoder(name)
    return dec


def decoder(type_name: str):
    """A function ``bytes -> SimpleNamespace`` for ``pkg/Type`` or ``pkg/msg/Type``."""
    dec = _decoder(short_type(type_name))

    def decode(data: bytes):
        if len(data) < 4 or data[1] != 1:
            raise CdrError("not little-endian CDR (bad encapsulation header)")
        try:
            msg, _ = dec(memoryview(data), 4)
        except struct.error as err:
            raise CdrError(f"message is cut short ({err})") from None
        return msg

    return decode


class DecoderFactory(McapDecoderFactory):
    """``mcap``'s decoder factory for our own recordings: our compiled decoder for a ``cdr``
    channel whose ``ros2msg`` schema is exactly the definition we write today; None otherwise
    (another format version, a type we do not know), so the next factory (``mcap_ros2``'s
    generic one) reads it.  Use it first in ``decoder_factories``, as with
    ``mcap.reader.make_reader``."""

    def decoder_for(self, message_encoding: str, schema: Schema | None):
        if schema is None or message_encoding != "cdr" or schema.encoding != "ros2msg":
            return None
        if short_type(schema.name) not in DEFINITIONS:
            return None
        if schema.data != _schema_bytes(schema.name):
            return None
        return decoder(schema.name)


def _schema_bytes(name: str) -> bytes:
    text = _SCHEMAS.get(name)
    if text is None:
        text = _SCHEMAS[name] = schema_text(name).encode()
    return text


_SCHEMAS: dict[str, bytes] = {}


__all__ = ["CdrError", "DecoderFactory", "decoder", "encoder"]
