"""What a recording carries to be replayed and re-scored: its run context as MCAP attachments.

Attachments (names are fixed so replay finds them):

* ``placement.yaml`` — the placement, its ``site:`` pointing at ``site.yaml``;
* ``site.yaml`` — the site (route, start, marker model), its ``map:`` pointing at ``map.yaml``;
* ``map.yaml`` + ``map.pgm`` — the occupancy map (trinary PGM: the loaded map is trinary anyway,
  so this reloads to the identical grid);
* ``robot.yaml``, ``filter.yaml`` — the robot and filter configs as the runtime passes them
  (any other attachments the caller gives are stored as they are).

The placement and site YAMLs are the original files' data with only the cross-reference
rewritten, so marker coordinates are kept to full precision rather than re-rounded.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import yaml

from plumbing.errors import InputError

PLACEMENT, SITE, MAP_YAML, MAP_IMAGE = "placement.yaml", "site.yaml", "map.yaml", "map.pgm"
ROBOT, FILTER = "robot.yaml", "filter.yaml"
MEDIA_TYPES = {
    ".yaml": "application/yaml",
    ".yml": "application/yaml",
    ".pgm": "image/x-portable-graymap",
    ".json": "application/json",
}


def media_type(name: str) -> str:
    return MEDIA_TYPES.get(Path(name).suffix.lower(), "application/octet-stream")


def _raw_yaml(path: Path | None) -> dict | None:
    if path is None or not Path(path).is_file():
        return None
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return None
    return data if isinstance(data, dict) else None


def build_attachments(site, placement) -> dict[str, bytes]:
    """The placement, site and map files for a recording (see the module doc)."""
    out: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory() as tmp:
        site.map.save(Path(tmp) / MAP_YAML)
        out[MAP_YAML] = (Path(tmp) / MAP_YAML).read_bytes()
        out[MAP_IMAGE] = (Path(tmp) / MAP_IMAGE).read_bytes()
    site_d = _raw_yaml(site.path)
    if site_d is not None:
        site_d["map"] = MAP_YAML
    else:
        site_d = site.to_yaml_dict(MAP_YAML)
    out[SITE] = yaml.safe_dump(site_d, sort_keys=False).encode()
    if placement is not None:
        pl_d = _raw_yaml(placement.path)
        if pl_d is not None:
            pl_d["site"] = SITE
        else:
            pl_d = placement.to_yaml_dict(SITE)
        out[PLACEMENT] = yaml.safe_dump(pl_d, sort_keys=False).encode()
    return out


def _safe_yaml(data: bytes, source: str, what: str) -> dict:
    """A YAML attachment (untrusted: it came with the recording) parsed with the same bounds as
    every other untrusted YAML (:mod:`plumbing.yaml_input`: size, nesting depth, alias
    expansion), so a billion-laughs or 5000-deep attachment is one InputError line."""
    from plumbing.yaml_input import MAX_YAML_BYTES, check_yaml_structure

    if len(data) > MAX_YAML_BYTES:
        raise InputError(source, f"YAML attachment is larger than {MAX_YAML_BYTES} bytes", what)
    try:
        text = data.decode("utf-8")
        check_yaml_structure(text)
        d = yaml.safe_load(text)
    except UnicodeDecodeError as err:
        raise InputError(source, f"YAML attachment is not UTF-8 (byte {err.start})", what) from None
    except (yaml.YAMLError, ValueError, OverflowError, TypeError, RecursionError) as err:
        lines = str(err).splitlines() or [type(err).__name__]
        raise InputError(source, f"malformed YAML: {lines[0][:200]}", what) from None
    if d is None:
        return {}
    if not isinstance(d, dict):
        raise InputError(source, "expected a YAML mapping", what)
    return d


def load_run_context(recording, tmpdir: str | Path, force: bool = False):
    """(site, placement, robot_cfg, filter_cfg) from a recording's attachments.

    The files are written into ``tmpdir`` (the loaders take paths and resolve references); the
    returned site and placement point there.  ``robot_cfg`` and ``filter_cfg`` are the parsed
    YAML mappings (``{}`` when the recording has none).  Missing placement/site/map attachments
    are an :class:`InputError` naming the recording.  So is one whose CRC does not match (one
    flipped bit can move a marker by a metre): ``force=True`` uses what the damaged record
    still holds, if it parses.
    """
    from placement.placement_file import load_placement
    from placement.site import load_site

    src = str(recording.path)
    att = dict(recording.attachments)
    damaged = getattr(recording, "damaged_attachments", {}) or {}
    for name in (PLACEMENT, SITE, MAP_YAML, MAP_IMAGE, ROBOT, FILTER):
        if name in damaged:
            if not force:
                raise InputError(
                    src,
                    f"attachment is damaged ({damaged[name]}); refusing to use it "
                    "(--force uses it anyway)",
                    f"attachments.{name}",
                )
            data = getattr(recording, "damaged_attachment_data", {}).get(name)
            if data is not None:
                att[name] = data
    tmpdir = Path(tmpdir)
    tmpdir.mkdir(parents=True, exist_ok=True)
    for name in (SITE, MAP_YAML, MAP_IMAGE):
        if name not in att:
            raise InputError(src, f"the recording has no '{name}' attachment", "attachments")
    # A hostile recording must not make the loaders open files outside it (``site: /dev/...``,
    # ``map: ../../x``): the cross-references must be the attachment names build_attachments
    # writes.  Parsing here also bounds the YAML before the loaders see it.
    refs = [(SITE, "map", MAP_YAML)] + ([(PLACEMENT, "site", SITE)] if PLACEMENT in att else [])
    for name, key, target in refs:
        ref = _safe_yaml(att[name], src, f"attachments.{name}").get(key)
        if ref != target:
            raise InputError(
                src,
                f"must refer to the '{target}' attachment, not {str(ref)[:80]!r}",
                f"attachments.{name}: {key}",
            )
    for name in (SITE, MAP_YAML, MAP_IMAGE, PLACEMENT):
        if name in att:
            (tmpdir / name).write_bytes(att[name])
    try:
        if PLACEMENT in att:
            placement = load_placement(tmpdir / PLACEMENT, check_walls=False)
            site = placement.site
        else:
            placement = None
            site = load_site(tmpdir / SITE)
    except InputError as err:
        # The loaders (bounded YAML, see plumbing.yaml_input) name the temporary copy; the
        # user knows the recording, so name it and the attachment instead.
        name = Path(err.source).name if Path(err.source).parent == tmpdir else err.source
        field = f"attachments.{name}" + (f": {err.field}" if err.field else "")
        raise InputError(src, err.problem, field) from None
    robot_cfg = _safe_yaml(att[ROBOT], src, f"attachments.{ROBOT}") if ROBOT in att else {}
    filter_cfg = _safe_yaml(att[FILTER], src, f"attachments.{FILTER}") if FILTER in att else {}
    _recorded_before_sheet_rules(filter_cfg)
    return site, placement, robot_cfg, filter_cfg


def _recorded_before_sheet_rules(filter_cfg: dict) -> None:
    """A geometric model's parameters recorded without a sheet rule's field come from a run
    before that rule (:mod:`runtime.localization.marker_geometry`), and its replay must put
    the sheets where that run's world and filter did; the defaults would move them and the
    replay would no longer reproduce the run:

    * without ``sheet_rays`` (before 2026-12-24 night): the wall face found from the sheet's
      centre alone, ``sheet_rays: 1``;
    * without ``sheet_clear`` (before 2026-12-25): a sheet's edge inside a wall stayed there,
      ``sheet_clear: false``."""
    params = filter_cfg.get("observation_params")
    if isinstance(params, dict) and "bearing_sigma_deg" in params:
        params.setdefault("sheet_rays", 1)
        params.setdefault("sheet_clear", False)
