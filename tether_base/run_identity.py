"""Run identity: which run a node serves, and the start-up handshake (docs/protocol.md).

Several runs may share one DDS domain; a run's messages must never steer another. Every run
has an unguessable id (`new_run_id`); the sim stamps it on every TetherState and Event, and a
peer (a controller, the recorder) serves one run: the one its `run_id` parameter names, or the
first it hears of. `tether_base.node.run_peer.RunPeer` does a peer's side of the handshake on
/tether/events (run_waiting from the sim, peer_ready from the peer, only once its outputs'
writers have matched their readers: `outputs_matched`) and tells states of its run's sim from
others. This module is the contract's part: ids, the handshake's words, a peer's membership.
"""

from __future__ import annotations

import re
import secrets
from typing import Callable

__all__ = ["RUN_ID_PARAMETER", "RUN_OVER_SAID", "RUN_WAITING", "PEER_READY", "RUN_END_KINDS",
           "NODE_ERROR", "new_run_id", "check_run_id", "outputs_matched", "RunMembership"]

RUN_ID_PARAMETER = "run_id"
# what a peer node's log says once its run is over and its work done (its last commands
# acknowledged): "<node>: run over (<why>), stopping". The runner reads it in the log of a
# node it had to kill: a hang in the node's rclpy teardown after this line cost the run nothing
RUN_OVER_SAID = "run over ("
RUN_WAITING = "run_waiting"
PEER_READY = "peer_ready"
RUN_END_KINDS = ("run_complete", "run_aborted")
NODE_ERROR = "node_error"  # a peer's own failure, e.g. the recorder's OS error (disk full)
_RUN_ID = re.compile(r"[A-Za-z0-9_.-]{1,64}")


def new_run_id() -> str:
    """32 hex digits from the OS's random source: not guessable from the pid or the time."""
    return secrets.token_hex(16)


def check_run_id(value: str) -> str:
    """The id if it is 1-64 characters of [A-Za-z0-9_.-], else ValueError (the allowed form)."""
    if not isinstance(value, str) or not _RUN_ID.fullmatch(value):
        raise ValueError("1-64 characters of A-Z a-z 0-9 _ . -")
    return value


def outputs_matched(counts, waited_s: float, patience_s: float) -> bool:
    """True when every output is ready for peer_ready (pure: no ROS).

    counts: (matched, shown) per output: the subscriptions its writer matched, and those the
    graph shows on its topic. Ready when each writer matched at least one and all that are
    shown; after `patience_s` of waiting, at least one is enough (a subscription the writer
    never matches, such as another tool's with an incompatible QoS, must not hold the run)."""
    for matched, shown in counts:
        if matched < 1 or (matched < shown and waited_s < patience_s):
            return False
    return True


class RunMembership:
    """Which run a peer serves (pure: no ROS).

    run_id: the run to serve; "" = the first run offered to `accepts` or `adopt`.
    on_join(run_id) is called once, when the run becomes known (at once for a given id).
    `dropped` counts the messages of other runs (and of none: an empty id) that were refused.
    """

    def __init__(self, run_id: str = "", on_join: Callable[[str], None] | None = None):
        self.run_id: str | None = check_run_id(run_id) if run_id else None
        self.dropped = 0
        self._on_join = on_join
        if self.run_id is not None and on_join is not None:
            on_join(self.run_id)

    def adopt(self, run_id: str) -> bool:
        """Serve `run_id` if no run is served yet; True if it is (now) the served run."""
        if self.run_id is None and run_id:
            self.run_id = run_id
            if self._on_join is not None:
                self._on_join(run_id)
        return run_id == self.run_id

    def accepts(self, run_id: str) -> bool:
        """True for a message of the served run (adopting the first one seen, if free)."""
        if run_id and (run_id == self.run_id or self.adopt(run_id)):
            return True
        self.dropped += 1
        return False
