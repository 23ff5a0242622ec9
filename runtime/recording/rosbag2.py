"""The rosbag2 bag folder around a recording: ``<name>/metadata.yaml`` + ``<name>/<name>_0.mcap``.

``ros2 bag info``, ``rosbags``' ``Reader(dir)`` / ``AnyReader([dir])`` and Foxglove open a bag
by its folder: the ``metadata.yaml`` (rosbag2 format version 8, storage ``mcap``) lists the
storage file, every topic with its type, serialization format, offered QoS profiles and message
count, and the bag's start time and duration.  The recorder writes it when it starts (no
messages yet, so a bag cut by a crash is still recognisable) and again when it closes.

:func:`resolve_recording` is how every command that takes a recording also takes the folder:
it reads the folder's ``metadata.yaml`` (bounded, untrusted) and returns the ``.mcap`` inside.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from plumbing.atomic import write_atomic
from plumbing.errors import InputError

METADATA_FILE = "metadata.yaml"
VERSION = 8  # rosbag2 Iron/Jazzy; offered_qos_profiles is a YAML string in this version


def bag_paths(out_dir: str | Path, name: str) -> tuple[Path, Path]:
    """``(bag folder, storage file)`` of the run ``name`` in ``out_dir``."""
    bag = Path(out_dir) / name
    return bag, bag / f"{name}_0.mcap"


def is_bag_storage(mcap_path: str | Path) -> bool:
    """Whether ``mcap_path`` is the storage file of a bag laid out by :func:`bag_paths`."""
    p = Path(mcap_path)
    return p.name == f"{p.parent.name}_0.mcap"


def metadata_dict(
    storage_name: str,
    topics: list[tuple[str, str, str, int]],
    start_ns: int,
    end_ns: int,
) -> dict:
    """The ``metadata.yaml`` mapping; ``topics`` holds (name, type, offered QoS YAML, count)."""
    count = sum(n for *_, n in topics)
    start = int(start_ns) if count else 0
    duration = max(0, int(end_ns) - int(start_ns)) if count else 0
    return {
        "rosbag2_bagfile_information": {
            "version": VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [storage_name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name,
                        "type": typ,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": qos,
                        "type_description_hash": "",
                    },
                    "message_count": int(n),
                }
                for name, typ, qos, n in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": storage_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": None,
            "ros_distro": "rctag-robot",
        }
    }


def write_metadata(bag_dir: str | Path, meta: dict) -> Path:
    """Write ``metadata.yaml`` atomically (a crash never leaves half of it)."""
    bag_dir = Path(bag_dir)
    path = bag_dir / METADATA_FILE
    text = yaml.safe_dump(meta, sort_keys=False, default_flow_style=False)
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def resolve_recording(path: str | Path) -> Path:
    """The ``.mcap`` a recording argument names: the path itself, or for a bag folder the
    storage file its ``metadata.yaml`` lists (a plain file name inside the folder)."""
    path = Path(path)
    if not path.is_dir():
        return path
    meta = path / METADATA_FILE
    if not meta.is_file():
        raise InputError(path, f"a folder without {METADATA_FILE}: not a rosbag2 bag", "recording")
    from plumbing.yaml_input import read_yaml

    info = read_yaml(meta, "bag metadata").get("rosbag2_bagfile_information")
    where = f"{METADATA_FILE}: rosbag2_bagfile_information"
    if not isinstance(info, dict):
        raise InputError(path, "expected a mapping", where)
    if info.get("storage_identifier") != "mcap":
        raise InputError(
            path, f"storage {str(info.get('storage_identifier'))[:40]!r} is not mcap", where
        )
    files = info.get("relative_file_paths")
    if not (isinstance(files, list) and files and all(isinstance(f, str) for f in files)):
        raise InputError(path, "expected a list of file names", where + ".relative_file_paths")
    if len(files) > 1:
        raise InputError(path, f"a split bag of {len(files)} files is not supported", where)
    name = files[0]
    if Path(name).name != name or name in ("", ".", "..") or not name.endswith(".mcap"):
        raise InputError(
            path, f"{name[:80]!r} is not an .mcap file name", where + ".relative_file_paths"
        )
    return path / name


__all__ = [
    "METADATA_FILE",
    "bag_paths",
    "is_bag_storage",
    "metadata_dict",
    "resolve_recording",
    "write_metadata",
]
