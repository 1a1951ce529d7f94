"""Errors of the wire contract (no ROS, no tether_sim import)."""

from __future__ import annotations

__all__ = ["MessageDefinitionError"]


class MessageDefinitionError(ValueError, LookupError):
    """A ``.msg`` definition cannot be found or parsed, or a type name is malformed."""
