"""DDS settings every TetherSim process gets unless the user chose their own.

- ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: discovery stays on this machine;
- FASTDDS_DEFAULT_PROFILES_FILE = dds_loopback.xml (beside this file): Fast DDS listens on
  127.0.0.1 only instead of 0.0.0.0 (the XML says what was measured), plus shared memory.
A user's own FASTDDS_DEFAULT_PROFILES_FILE / FASTRTPS_DEFAULT_PROFILES_FILE or discovery
range wins.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import MutableMapping

__all__ = ["LOOPBACK_PROFILE", "apply_dds_defaults"]

LOOPBACK_PROFILE = Path(__file__).with_name("dds_loopback.xml")
_PROFILE_VARIABLES = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")


def apply_dds_defaults(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Set the loopback defaults in `env` (default: this process's environment) where unset."""
    env = os.environ if env is None else env
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if not any(env.get(name) for name in _PROFILE_VARIABLES):
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(LOOPBACK_PROFILE)
    return env
