"""Rewrite a crash-cut (or damaged) recording into a complete, indexed MCAP that every tool opens.

After ``kill -9`` the recording has no summary and no footer.  Our reader reads it by a linear
scan (:mod:`runtime.recording.mcap_reader`), but ``mcap``'s indexed reader, ``rosbags`` and
``rerun mcap convert`` need the footer.  :func:`recover` reads the readable part — every intact
chunk, with the header, schemas, channels, attachments and metadata records — and writes it
again through ``mcap``'s writer, which adds the chunk and message indexes, the statistics and
the footer: what ``mcap recover`` and ``ros2 bag reindex`` do.  Message bytes are copied as
they are; nothing is decoded or re-encoded.  A ``-o`` without ``.mcap`` is a rosbag2 bag folder
(:mod:`runtime.recording.rosbag2`).

:func:`find_cut_recordings` is what ``robot-run`` uses to point at such files when it starts.
"""

from __future__ import annotations

from pathlib import Path

from mcap.writer import CompressionType, Writer

from plumbing.atomic import check_replaceable, write_atomic
from plumbing.errors import InputError
from runtime.recording import rosbag2
from runtime.recording.limits import ReadLimits
from runtime.recording.mcap_reader import (
    MAGIC,
    MAX_IN_MEMORY_BYTES,
    _Raw,
    _read_indexed,
    _read_linear,
)

MAX_SCANNED = 2000  # entries of an output folder looked at for cut recordings


def _read_raw(path: Path, src: str) -> _Raw:
    from plumbing.yaml_input import check_regular_file

    check_regular_file(path, "recording")
    size = path.stat().st_size
    if size > MAX_IN_MEMORY_BYTES:
        raise InputError(src, f"file is {size} bytes: too large to recover in memory")
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise InputError(src, "not an MCAP file (bad magic bytes)")
        raw = _read_indexed(f, _Raw(src, ReadLimits.from_env()), size, lambda _t: True)
        if raw is None:
            raw = _read_linear(f, _Raw(src, ReadLimits.from_env()), size, lambda _t: True)
    if raw.header is None:
        raise InputError(src, "no MCAP header record: nothing to recover")
    return raw


def _write(raw: _Raw, out: Path) -> dict[str, tuple[str, str, int]]:
    """Write ``raw`` as a complete MCAP; returns per topic (type, offered QoS, count)."""
    topics: dict[str, tuple[str, str, int]] = {}
    with open(out, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start(profile=raw.header.profile, library=raw.header.library)
        for name, md in raw.metadata.items():
            w.add_metadata(name, md)
        for name, data in raw.attachments.items():
            from runtime.recording.context import media_type

            log_time, create_time = raw.attachment_times.get(name, (0, 0))
            w.add_attachment(create_time, log_time, name, media_type(name), data)
        sids: dict[int, int] = {}
        cids: dict[int, int] = {}
        for ch, msg in raw.messages:
            cid = cids.get(ch.id)
            if cid is None:
                schema = raw.schemas.get(ch.schema_id)
                if schema is not None and schema.id not in sids:
                    sids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
                sid = sids[schema.id] if schema is not None else 0
                cid = cids[ch.id] = w.register_channel(
                    ch.topic, ch.message_encoding, sid, dict(ch.metadata)
                )
                typ = schema.name if schema is not None else ""
                qos = ch.metadata.get("offered_qos_profiles", "")
                topics.setdefault(ch.topic, (typ, qos, 0))
            w.add_message(cid, msg.log_time, msg.data, msg.publish_time, msg.sequence)
            typ, qos, n = topics[ch.topic]
            topics[ch.topic] = (typ, qos, n + 1)
        w.finish()
    return topics


def recover(src_path: str | Path, out: str | Path) -> dict:
    """Rewrite the readable part of ``src_path`` (a ``.mcap`` or bag folder) into ``out``: a
    ``.mcap`` file, or a bag folder when ``out`` has no ``.mcap`` suffix.  Atomic: a failure
    leaves no output.  Returns what was kept and what was lost."""
    given = Path(src_path)
    src = str(given)
    path = rosbag2.resolve_recording(given)
    out = Path(out)
    bag = out.suffix != ".mcap"
    if bag:
        if out.exists() and not (out.is_dir() and not any(out.iterdir())):
            raise InputError(
                out, "exists (a bag folder is written new, or into an empty one)", "-o"
            )
        target = out / f"{out.name}_0.mcap"
    else:
        check_replaceable(out, "-o")
        target = out
    if target.resolve() == path.resolve():
        raise InputError(out, "would overwrite the recording itself", "-o")
    raw = _read_raw(path, src)
    counts: dict[str, tuple[str, str, int]] = {}

    def writer(tmp: Path) -> None:
        counts.update(_write(raw, tmp))

    if bag:
        out.mkdir(parents=True, exist_ok=True)
    try:
        write_atomic(target, writer)
        if bag:
            times = [m.log_time for _, m in raw.messages]
            rows = [(t, typ, qos, n) for t, (typ, qos, n) in counts.items()]
            meta = rosbag2.metadata_dict(
                target.name, rows, min(times, default=0), max(times, default=0)
            )
            rosbag2.write_metadata(out, meta)
    except BaseException:
        if bag:
            target.unlink(missing_ok=True)
            if not any(out.iterdir()):
                out.rmdir()
        raise
    return {
        "recording": src,
        "output": str(out),
        "messages": len(raw.messages),
        "topics": {t: n for t, (_, _, n) in sorted(counts.items())},
        "attachments": sorted(raw.attachments),
        "was_cut": raw.truncated,
        "damaged_chunks": raw.damaged_chunks,
        "skipped_bytes": raw.skipped_bytes,
        "damaged_attachments": dict(raw.damaged_attachments),
        "orphan_messages": raw.orphans,
    }


def is_cut(path: Path) -> bool:
    """An MCAP that starts like one and does not end with the closing magic."""
    try:
        with open(path, "rb") as f:
            if f.read(len(MAGIC)) != MAGIC:
                return False
            f.seek(0, 2)
            if f.tell() < 2 * len(MAGIC):
                return True
            f.seek(-len(MAGIC), 2)
            return f.read(len(MAGIC)) != MAGIC
    except OSError:
        return False


def recovered_name(cut: Path) -> Path:
    """Where the recovered copy of ``cut`` (a ``.mcap`` or a bag folder) is suggested to go."""
    if cut.suffix == ".mcap":
        return cut.with_name(f"{cut.stem}-recovered.mcap")
    return cut.with_name(f"{cut.name}-recovered")


def find_cut_recordings(out_dir: str | Path) -> list[Path]:
    """The cut recordings in ``out_dir`` not yet recovered: top-level ``*.mcap`` files and bag
    folders (a bounded look: the first :data:`MAX_SCANNED` entries)."""
    out_dir = Path(out_dir)
    found: list[Path] = []
    try:
        entries = sorted(out_dir.iterdir())[:MAX_SCANNED]
    except OSError:
        return found
    for e in entries:
        try:
            if recovered_name(e).exists():
                continue
            if e.suffix == ".mcap" and e.is_file() and is_cut(e):
                found.append(e)
            elif e.is_dir():
                storage = e / f"{e.name}_0.mcap"
                if storage.is_file() and is_cut(storage):
                    found.append(e)
        except OSError:
            continue
    return found


__all__ = ["find_cut_recordings", "is_cut", "recover", "recovered_name"]
