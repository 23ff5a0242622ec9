"""One module per bus message type, each declaring its whole recording mapping (topics, ROS 2
types, ``to_ros``, ``from_ros``, Rerun); :mod:`runtime.recording.message_table` lists them."""
