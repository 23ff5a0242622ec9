"""The message table drives the recorder, the reader and the Rerun logger: every bus message
type has one declaration, every topic a recording holds is declared, and our CDR codec plugs
into mcap's decoder factories."""

from __future__ import annotations

import ast
from pathlib import Path

from mcap.reader import make_reader
from mcap.records import Schema

from runtime.messages import MESSAGE_TYPES
from runtime.recording import McapRecorder, cdr, message_table, synthetic
from runtime.recording.ros2_msgs import DEFINITIONS, schema_text, short_type

ROOT = Path(__file__).resolve().parents[2]


def test_every_message_type_has_one_declaration_with_known_ros_types():
    assert set(message_table.TABLE) >= set(MESSAGE_TYPES)
    assert len({k.cls for k in message_table.KINDS}) == len(message_table.KINDS)
    for kind in message_table.KINDS:
        assert set(kind.reads) <= set(kind.topics), kind.cls
        assert (kind.from_ros is None) == (not kind.reads), kind.cls
        for t in kind.topics:
            assert short_type(t.ros_type) in DEFINITIONS, t
    for t in message_table.TOPICS:
        # a file's topic name resolves back to its declaration
        name = t.name(i=3, prefix="/filters/kld")
        assert message_table.topic_of(name) is not None and message_table.topic_of(name)[0] == t


def test_a_recording_holds_only_declared_topics_with_their_types(tmp_path):
    site, placement = synthetic.make_site(tmp_path / "site")
    path = tmp_path / "r.mcap"
    rec = McapRecorder(path, site, placement, estimate_prefix="/filters/{filter}")
    for m in synthetic.messages(3.0, cameras=2):
        rec.handle(m)
    rec.close()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    seen = set()
    for ch in summary.channels.values():
        found = message_table.topic_of(ch.topic)
        assert found is not None, ch.topic
        assert summary.schemas[ch.schema_id].name == found[0].ros_type
        seen.add(found[0])
    # every type's topics appear (the run's /tf map→odom aside: replay's filters drive none)
    assert set(message_table.TOPICS) - seen == set()


def test_our_codec_is_an_mcap_decoder_factory_for_exactly_our_schemas():
    factory = cdr.DecoderFactory()
    name = "nav_msgs/msg/Odometry"
    ours = Schema(id=1, name=name, encoding="ros2msg", data=schema_text(name).encode())
    assert factory.decoder_for("cdr", ours) is not None
    other = Schema(id=2, name=name, encoding="ros2msg", data=b"float64 x\n")
    assert factory.decoder_for("cdr", other) is None  # mcap_ros2's generic one reads it
    assert factory.decoder_for("json", ours) is None


def test_writer_reader_and_logger_hold_no_per_type_code():
    """They import no bus message type: what a type becomes is the table's."""
    for module in ("mcap_writer", "mcap_reader", "rerun_logger", "foxglove_live"):
        tree = ast.parse((ROOT / "runtime" / "recording" / f"{module}.py").read_text())
        names = {
            a.name
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and node.module == "runtime.messages"
            for a in node.names
        }
        assert names <= {"FilterEstimate"}, (module, names)  # Recording.estimates() groups them
