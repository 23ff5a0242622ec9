"""Reading small untrusted YAML files: bounded size, depth and alias expansion.

``yaml.safe_load`` already refuses to build Python objects from tags, but on its own it is not
enough for hostile files:

* deeply nested flow collections (``[[[[...]]]]``) make PyYAML's recursive composer raise
  ``RecursionError``;
* anchors and aliases ("billion laughs") build a small shared object graph that explodes when
  anything walks it (pydantic's ``model_dump`` of a free-form ``dict`` copied 9**9 strings in a
  test: 14 GB and minutes);
* a 5000-digit integer makes ``int()`` raise ``ValueError`` and an impossible timestamp makes
  ``datetime`` raise one.

So the file is read with a byte bound, its event stream (PyYAML's parser is iterative, it never
recurses) is checked for nesting depth and for the number of nodes it would have with every
alias expanded, and only then composed.  Every failure is one :class:`InputError` line.
"""

from __future__ import annotations

import stat
from pathlib import Path

import yaml

from plumbing.errors import InputError

MAX_YAML_BYTES = 1_000_000
MAX_YAML_DEPTH = 64
# Nodes with aliases expanded.  The largest legitimate files (a 10 000-waypoint route, 4096
# markers, 10 000 sim events) have well under 100 000.
MAX_YAML_NODES = 500_000
# libyaml when PyYAML was built with it: a 1 MB file parses in under a second instead of ten.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def check_regular_file(path: Path, what: str) -> None:
    """Raise InputError unless ``path`` (after symlinks) is an existing regular file."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(path, f"{what} file not found") from None
    except (OSError, ValueError) as err:  # ValueError: NUL byte in the path
        raise InputError(path, f"{what} file cannot be opened: {_reason(err)}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(path, f"{what} file is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(path, f"{what} file is not a regular file (a device, pipe or socket)")


def resolve_path(path: Path, source, field: str) -> Path:
    """``path.resolve()``, or one InputError naming ``source`` and ``field`` when it cannot be
    resolved: a symlink loop makes ``Path.resolve`` raise ``RuntimeError`` (Python 3.11-3.12)
    or ``OSError`` (ELOOP, later versions)."""
    try:
        return Path(path).resolve()
    except RuntimeError:
        raise InputError(source, f"symlink loop: {path}", field) from None
    except (OSError, ValueError) as err:
        raise InputError(source, f"cannot resolve {path}: {_reason(err)}", field) from None


def read_bounded(path: Path, limit: int, what: str) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (checked while reading, too)."""
    path = Path(path)
    check_regular_file(path, what)
    try:
        with path.open("rb") as fh:
            data = fh.read(limit + 1)
    except OSError as err:
        raise InputError(path, f"{what} file cannot be read: {_reason(err)}") from None
    if len(data) > limit:
        raise InputError(path, f"{what} file is larger than {limit} bytes")
    return data


def read_yaml(path: str | Path, what: str = "YAML") -> dict:
    """Read a small untrusted YAML mapping with ``yaml.safe_load``; errors name the file."""
    path = Path(path)
    raw = read_bounded(path, MAX_YAML_BYTES, what)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(path, f"{what} file is not UTF-8 text (byte {err.start})") from None
    try:
        check_yaml_structure(text)
        data = yaml.load(text, Loader=_LOADER)  # a safe loader, like safe_load
    except _YamlShape as err:
        raise InputError(path, str(err)) from None
    except yaml.YAMLError as err:
        raise InputError(path, f"malformed YAML: {_first_line(err)}") from None
    except (ValueError, OverflowError, TypeError, RecursionError) as err:
        raise InputError(path, f"malformed YAML: {_first_line(err)}") from None
    if not isinstance(data, dict):
        raise InputError(path, "expected a YAML mapping at the top level")
    return data


class _YamlShape(ValueError):
    pass


def check_yaml_structure(
    text: str, max_depth: int = MAX_YAML_DEPTH, max_nodes: int = MAX_YAML_NODES
) -> None:
    """Raise ``ValueError`` if the YAML nests deeper than ``max_depth`` or, with every alias
    expanded, would hold more than ``max_nodes`` nodes.  Linear in the size of the text."""
    expanded: dict[str, int] = {}  # anchor -> nodes of its subtree, aliases expanded
    stack: list[list] = []  # open collections: [anchor, nodes so far]
    total = 0
    for ev in yaml.parse(text, Loader=_LOADER):
        if isinstance(ev, yaml.CollectionStartEvent):
            stack.append([ev.anchor, 1])
            if len(stack) > max_depth:
                raise _YamlShape(f"YAML nests deeper than {max_depth} levels")
            continue
        if isinstance(ev, yaml.CollectionEndEvent):
            anchor, n = stack.pop()
            if anchor is not None:
                expanded[anchor] = n
        elif isinstance(ev, yaml.ScalarEvent):
            n = 1
            if ev.anchor is not None:
                expanded[ev.anchor] = 1
        elif isinstance(ev, yaml.AliasEvent):
            if any(a == ev.anchor for a, _ in stack):
                raise _YamlShape(f"YAML alias *{ev.anchor} refers to itself (a cycle)")
            n = expanded.get(ev.anchor, 1)  # an undefined alias fails later, in the composer
        else:
            continue
        if stack:
            stack[-1][1] += n
            n = stack[-1][1]
        else:
            total += n
            n = total
        if n > max_nodes:
            raise _YamlShape(
                f"YAML would expand to more than {max_nodes} nodes (anchors/aliases bomb?)"
            )


def _first_line(err: BaseException) -> str:
    lines = str(err).splitlines()
    return (lines[0] if lines else type(err).__name__)[:200]


def _reason(err: BaseException) -> str:
    return getattr(err, "strerror", None) or _first_line(err)


__all__ = [
    "MAX_YAML_BYTES",
    "MAX_YAML_DEPTH",
    "MAX_YAML_NODES",
    "check_regular_file",
    "resolve_path",
    "check_yaml_structure",
    "read_bounded",
    "read_yaml",
]
