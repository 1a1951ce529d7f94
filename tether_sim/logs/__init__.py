"""MCAP run logs with rosbag2 conventions, written and read without ROS.

- :class:`McapLogWriter`: stream messages (raw CDR from rclpy, or dicts encoded here) to an
  MCAP file; :func:`install_signal_close` keeps the file valid on SIGINT/SIGTERM.
- :func:`open_log`: topics, decoded messages, metadata and the embedded scenario.
- :mod:`tether_msgs_py.msg_definitions` (re-exported): where ``.msg`` files are found and how
  schemas are built.
"""

from .errors import (
    LogError,
    LogExistsError,
    LogFormatError,
    LogNotFoundError,
    LogWriteError,
    MessageDefinitionError,
    TruncatedLogWarning,
)
from tether_msgs_py.msg_definitions import (
    build_ros2msg_schema, find_msg_file, load_msg_text, normalize_type_name)
from .reader import LogMessage, McapLog, RawLogMessage, TopicInfo, message_to_dict, open_log
from .writer import (
    SCENARIO_METADATA_KEY,
    SCENARIO_METADATA_NAME,
    McapLogWriter,
    install_signal_close,
)

__all__ = [
    "McapLogWriter",
    "install_signal_close",
    "SCENARIO_METADATA_NAME",
    "SCENARIO_METADATA_KEY",
    "open_log",
    "McapLog",
    "TopicInfo",
    "LogMessage",
    "RawLogMessage",
    "message_to_dict",
    "build_ros2msg_schema",
    "find_msg_file",
    "load_msg_text",
    "normalize_type_name",
    "LogError",
    "LogFormatError",
    "LogNotFoundError",
    "LogWriteError",
    "LogExistsError",
    "MessageDefinitionError",
    "TruncatedLogWarning",
]
