"""Where a replay's estimates go: TUM files, one ``.rrd`` side by side, a new MCAP.

The ``.rrd`` and the MCAP are written by the runtime's own sinks
(:class:`~runtime.recording.rerun_logger.RerunLogger`,
:class:`~runtime.recording.mcap_writer.McapRecorder`) fed from the recording: every recorded
message in its original order, and each replayed filter's estimate right after the live
estimate of the same step, as a :class:`FilterEstimate` named after the filter — so the map view
shows every filter's arrow, ellipse, particles and trajectory next to the truth, and the MCAP
puts each filter under ``/filters/<name>/...``.  Files are written to a temporary name and
renamed when complete.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from plumbing.atomic import write_atomic
from runtime.messages import FilterEstimate
from runtime.recording.context import FILTER, ROBOT
from runtime.replay.engine import FilterRun
from runtime.replay.inputs import ReplayInputs
from runtime.replay.metrics import write_tum


def merged_messages(inputs: ReplayInputs, runs: list[FilterRun]) -> list:
    """The recording's messages with each replayed estimate after the live one of its step."""
    live_name = inputs.filter_name
    out = []
    k = 0
    for m in inputs.recording.messages:
        out.append(m)
        if isinstance(m, FilterEstimate) and m.filter == live_name:
            for r in runs:
                if k < len(r.t):
                    p = r.particles[k] if k < len(r.particles) else None
                    w = r.weights[k] if k < len(r.weights) else None
                    out.append(
                        FilterEstimate(
                            float(r.t[k]),
                            r.name,
                            r.mean[k].copy(),
                            r.cov[k].copy(),
                            float(r.ess[k]),
                            float(r.spread[k]),
                            p,
                            w,
                            {},
                        )
                    )
            k += 1
    return out


def write_tum_dir(directory: Path, inputs: ReplayInputs, runs: list[FilterRun]) -> dict[str, str]:
    directory.mkdir(parents=True, exist_ok=True)
    files = {}
    if len(inputs.truth):
        tr = inputs.truth
        files["ground_truth"] = str(
            write_tum(directory / "ground_truth.tum", tr[:, 0], tr[:, 1], tr[:, 2], tr[:, 3])
        )
    for r in runs:
        name = "".join(c if c.isalnum() or c in "-_." else "_" for c in r.name)
        files[r.name] = str(
            write_tum(directory / f"{name}.tum", r.t, r.mean[:, 0], r.mean[:, 1], r.mean[:, 2])
        )
    return files


def write_rrd(path: Path, inputs: ReplayInputs, runs: list[FilterRun]) -> str:
    from runtime.recording.rerun_logger import RerunLogger

    def _write(tmp: Path) -> None:
        logger = RerunLogger(f"save:{tmp}", inputs.site, inputs.placement, inputs.rig)
        try:
            for m in merged_messages(inputs, runs):
                logger.handle(m)
        finally:
            logger.close()

    return str(write_atomic(path, _write))


def write_mcap(path: Path, inputs: ReplayInputs, runs: list[FilterRun], extra_meta: dict) -> str:
    from runtime.recording import McapRecorder
    from runtime.recording.context import build_attachments

    rec = inputs.recording
    generated = set(build_attachments(inputs.site, inputs.placement))
    attachments = {k: v for k, v in rec.attachments.items() if k not in generated}
    for k in (ROBOT, FILTER):
        if k in rec.attachments:
            attachments[k] = rec.attachments[k]
    meta = {
        k: v
        for k, v in rec.metadata.items()
        if k not in ("producer", "software_version", "format_version", "time_origin_ns")
    }
    meta.update({k: str(v) for k, v in extra_meta.items()})
    def _write(tmp: Path) -> None:
        w = McapRecorder(
            tmp,
            inputs.site,
            inputs.placement,
            inputs.rig,
            attachments=attachments,
            metadata=meta,
            estimate_prefix="/filters/{filter}",
            time_origin_ns=rec.time_origin_ns,
        )
        try:
            for m in merged_messages(inputs, runs):
                w.handle(m)
        finally:
            w.close()

    return str(write_atomic(path, _write))


def particle_stride(n_estimates: int, keep: int = 400) -> int:
    """Keep particles at about ``keep`` estimate points (memory bound for long recordings)."""
    return max(1, int(np.ceil(n_estimates / keep)))
