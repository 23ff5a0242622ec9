"""Recording the run: the MCAP recorder (ROS 2 messages, rosbag2 layout), its reader (also for
files cut short by a crash) and the Rerun logger with its blueprint.

What each bus message type becomes (topics, ROS 2 types, back again, Rerun) is one declaration
in :mod:`runtime.recording.message_table`.  Both writers take messages through ``handle(msg)``:
live from a bus tap through :mod:`runtime.pipeline.sinks`, in replay directly.
"""

from runtime.recording.context import load_run_context
from runtime.recording.mcap_reader import Recording, read_recording
from runtime.recording.mcap_writer import McapRecorder

__all__ = ["McapRecorder", "Recording", "load_run_context", "read_recording"]
