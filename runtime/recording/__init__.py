"""Recording the run: the MCAP recorder (ROS 2 messages, rosbag2 layout), its reader (also for
files cut short by a crash) and the Rerun logger with its blueprint.

Both writers are plain subscribers of :class:`runtime.bus.Bus`, so replay feeds them from a
recording exactly as the live pipeline does.
"""

from runtime.recording.context import load_run_context
from runtime.recording.mcap_reader import Recording, read_recording
from runtime.recording.mcap_writer import McapRecorder

__all__ = ["McapRecorder", "Recording", "load_run_context", "read_recording"]
