"""Which node published a message: the middleware's publisher gid, named by the ROS graph."""

from __future__ import annotations

import time

__all__ = ["PublisherNames", "gid_of", "participant_of"]


def participant_of(info) -> bytes | None:
    """The publishing participant of a message, from its rclpy message info: the first 12
    bytes of the DDS publisher id (the GUID prefix, shared by every endpoint of one process's
    context). None when the middleware gave no publisher id."""
    gid = gid_of(info)
    return gid[:12] if gid is not None else None


class PublisherNames:
    """Node name of a command's publisher, from the middleware's publisher gid and the graph.

    The graph is asked again when a gid is not known yet, at most every `refresh_period_s`
    (a flood from an unknown publisher costs one graph query per period, not per message).
    """

    def __init__(self, node, topic: str, refresh_period_s: float = 0.1):
        self._node, self._topic, self._period = node, topic, refresh_period_s
        self._names: dict[bytes, str] = {}
        self._next_refresh = 0.0

    def refresh(self) -> None:
        # a participant whose ROS discovery info has not arrived yet is listed under the
        # placeholder name: not known yet, asked again later
        # merged, not replaced: a publisher that left the graph (a controller exiting after
        # the run) keeps its name for the messages of it still queued
        self._names.update({bytes(i.endpoint_gid): i.node_name
                            for i in self._node.get_publishers_info_by_topic(self._topic)
                            if i.node_name != "_NODE_NAME_UNKNOWN_"})
        self._next_refresh = time.monotonic() + self._period

    def node_of(self, info) -> str | None:
        gid = gid_of(info)
        return None if gid is None else self.name_of(gid)

    def name_of(self, gid: bytes) -> str | None:
        """The node name of the publisher `gid` (None: not in the graph yet, or gone unseen)."""
        name = self._names.get(gid)
        if name is None and time.monotonic() >= self._next_refresh:
            self.refresh()
            name = self._names.get(gid)
        return name


def gid_of(info) -> bytes | None:
    """The publisher gid of a message, from its rclpy message info (None: the middleware gave
    none)."""
    gid = info.get("publisher_gid") if isinstance(info, dict) else None
    data = gid.get("data") if isinstance(gid, dict) else None
    return bytes(data) if data is not None else None
