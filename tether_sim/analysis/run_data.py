"""Per-step arrays of a run, built from published messages (dicts or decoded MCAP messages)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from tether_msgs_py.topics import (COMMAND_TOPIC, ESTIMATE_TOPIC, EVENTS_TOPIC, MODEL_TOPIC,
                                   STATE_TOPIC)

__all__ = ["RunData"]


_REQUIRED = object()


def _get(msg: Any, name: str, default: Any = _REQUIRED):
    """A field of a message object or dict; `default` for fields an older log may lack."""
    if isinstance(msg, dict):
        return msg[name] if default is _REQUIRED else msg.get(name, default)
    return getattr(msg, name) if default is _REQUIRED else getattr(msg, name, default)


def _stamp_s(msg: Any) -> float:
    stamp = _get(_get(msg, "header"), "stamp")
    return _get(stamp, "sec") + 1e-9 * _get(stamp, "nanosec")


def _estimates(msgs: list) -> dict:
    """The estimate_* fields of RunData from /tether/estimate messages."""
    if not msgs:
        return {}
    return {"estimate_step": np.array([int(_get(m, "step")) for m in msgs], np.int64),
            "estimate_q": np.array([list(_get(m, "q")) for m in msgs], float),
            "estimate_q_dot": np.array([list(_get(m, "q_dot")) for m in msgs], float)}


@dataclass
class RunData:
    scenario_yaml: str | None
    model: str  # TetherState.model: what analysis dispatches on
    coordinate_names: tuple[str, ...]
    tether_names: tuple[str, ...]
    step: np.ndarray  # per state
    time_s: np.ndarray
    q: np.ndarray  # (n, n_coords)
    q_dot: np.ndarray
    tension_N: np.ndarray  # (n, n_tethers)
    length_m: np.ndarray
    unstretched_length_m: np.ndarray
    energy_J: np.ndarray
    angular_momentum: np.ndarray
    output_names: tuple[str, ...]
    outputs: np.ndarray
    command_step: np.ndarray
    command_channels: tuple[str, ...]
    command_values: np.ndarray  # (n_commands, n_channels)
    command_saturated: np.ndarray
    command_modes: list[str]
    events: list[dict] = field(default_factory=list)  # kind, source, detail, step, time_s
    # which controller(s) answered (ActuatorCommand.controller, in order of appearance) and the
    # model's input channels (TetherState.input_names; empty in logs older than that field)
    controllers: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    # commands dropped because no state of the log has their step (a command is matched to
    # the state it answers by step; one for a step the log holds no state of has no time)
    unmatched_commands: int = 0
    run_id: str = ""  # TetherState.run_id ('' in logs older than that field)
    foreign_messages: int = 0  # commands and events of another run in the log, left out
    malformed_commands: int = 0  # commands not of the run's channels or of ragged arrays
    # /tether/estimate of the run (output feedback): per estimate its step, q and q_dot
    estimate_step: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    estimate_q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    estimate_q_dot: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    # per state, TetherState.applied_inputs in input_names order: what the sim integrated over
    # the period that ended at that state (zeros at step 0); (0, 0) in logs without the field
    applied_inputs: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    # the run's /tether/model (ModelDescription fields as a dict; {} in logs without it): the
    # coordinates' units, what q_dot holds, input limits, the operating point
    model_description: dict = field(default_factory=dict)
    # per state, TetherState.applied_command_step: the step whose command gave applied_inputs
    # (-1: none, or a log older than the field)
    applied_command_step: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    # per command, the node that published it (the recorder's record, over ROS 2); () where the
    # log does not say (in-process runs, older logs). integrated_node: the one the sim took
    command_publisher: tuple[str, ...] = ()
    integrated_node: str = ""
    # False: the log's writer did not close it (killed, a full disk): the data is what
    # precedes the damage (tether_sim.logs.McapLog.complete)
    log_complete: bool = True
    # the run's commands in the log per publishing node, also those left out above (unmatched,
    # malformed): what the outcome reconciles with the sim's admissions; {} where not known
    logged_commands_by_node: dict[str, int] = field(default_factory=dict)

    @classmethod
    def from_messages(cls, states: Iterable[Any], commands: Iterable[Any], events: Iterable[Any],
                      scenario_yaml: str | None = None, estimates: Iterable[Any] = (),
                      model_descriptions: Iterable[Any] = (),
                      command_publishers: Iterable[str] | None = None,
                      integrated_node: str = "") -> "RunData":
        """`command_publishers`: the publishing node of each of `commands` (same order)."""
        states, commands = list(states), list(commands)
        publisher_of = ({id(m): str(p) for m, p in zip(commands, command_publishers)}
                        if command_publishers is not None else None)
        if not states:
            raise ValueError("the run holds no /tether/state message")
        run_ids = list(dict.fromkeys(str(_get(m, "run_id", "")) for m in states))
        if len(run_ids) > 1:  # a recorder that took two runs' states (before run identity)
            raise ValueError(f"the log holds the states of {len(run_ids)} runs (run_id "
                             f"{', '.join(repr(r) for r in run_ids[:4])}): two runs shared a "
                             "domain and a recorder; analyse a log of one run")
        run_id = run_ids[0]
        events = list(events)
        n_before = len(commands) + len(events)
        commands = [m for m in commands if str(_get(m, "run_id", "")) == run_id]
        events = [e for e in events if str(_get(e, "run_id", "")) == run_id]
        foreign = n_before - len(commands) - len(events)
        by_node: dict[str, int] = {}
        for m in commands if publisher_of is not None else ():
            by_node[publisher_of[id(m)]] = by_node.get(publisher_of[id(m)], 0) + 1
        if foreign:
            warnings.warn(f"{foreign} commands or events of another run than the states' "
                          f"({run_id!r}) are left out of the analysis", RuntimeWarning,
                          stacklevel=2)
        state_steps = {int(_get(m, "step")) for m in states}
        matched = [m for m in commands if int(_get(m, "step")) in state_steps]
        unmatched = len(commands) - len(matched)
        if unmatched:
            warnings.warn(f"{unmatched} of {len(commands)} commands answer a step with no "
                          "state in the log; they are left out of the analysis", RuntimeWarning,
                          stacklevel=2)
        commands, malformed = _well_formed(matched, tuple(_get(states[0], "input_names", ())))
        if malformed:
            warnings.warn(f"{malformed} of {len(commands) + malformed} commands do not have the "
                          "run's channels or their arrays differ in length (the sim integrated "
                          "none of them); they are left out of the analysis", RuntimeWarning,
                          stacklevel=2)

        def stack(msgs, name, dtype=float):
            return np.array([list(_get(m, name)) for m in msgs], dtype=dtype)

        first = states[0]
        channels = tuple(_get(commands[0], "channel_names")) if commands else ()
        return cls(
            scenario_yaml=scenario_yaml,
            model=str(_get(first, "model")),
            coordinate_names=tuple(_get(first, "coordinate_names")),
            tether_names=tuple(_get(first, "tether_names")),
            step=np.array([_get(m, "step") for m in states], dtype=np.int64),
            time_s=np.array([_stamp_s(m) for m in states]),
            q=stack(states, "q"),
            q_dot=stack(states, "q_dot"),
            tension_N=stack(states, "tension"),
            length_m=stack(states, "length"),
            unstretched_length_m=stack(states, "unstretched_length"),
            energy_J=np.array([_get(m, "energy") for m in states]),
            angular_momentum=np.array([_get(m, "angular_momentum") for m in states]),
            output_names=tuple(_get(first, "output_names")),
            outputs=stack(states, "outputs"),
            command_step=np.array([_get(m, "step") for m in commands], dtype=np.int64),
            command_channels=channels,
            command_values=stack(commands, "values") if commands else np.zeros((0, 0)),
            command_saturated=(stack(commands, "saturated", bool) if commands
                               else np.zeros((0, 0), bool)),
            command_modes=[_get(m, "mode") for m in commands],
            events=[{"kind": _get(e, "kind"), "source": _get(e, "source"),
                     "detail": _get(e, "detail"), "step": int(_get(e, "step")),
                     "time_s": _stamp_s(e),
                     "value_names": [str(n) for n in _get(e, "value_names", ())],
                     "values": [float(v) for v in _get(e, "values", ())]} for e in events],
            controllers=tuple(dict.fromkeys(str(_get(m, "controller")) for m in commands)),
            input_names=tuple(_get(first, "input_names", ())),
            unmatched_commands=unmatched,
            malformed_commands=malformed,
            run_id=run_id,
            foreign_messages=foreign,
            command_publisher=(tuple(publisher_of[id(m)] for m in commands)
                               if publisher_of is not None else ()),
            integrated_node=integrated_node if publisher_of is not None else "",
            logged_commands_by_node=by_node,
            applied_inputs=_applied_inputs(states, tuple(_get(first, "input_names", ()))),
            applied_command_step=np.array([int(_get(m, "applied_command_step", -1))
                                           for m in states], dtype=np.int64),
            model_description=_description(model_descriptions, run_id,
                                           tuple(_get(first, "coordinate_names"))),
            **_estimates([m for m in estimates if str(_get(m, "run_id", "")) == run_id]),
        )

    @classmethod
    def from_record(cls, record, scenario_yaml: str | None = None) -> "RunData":
        return cls.from_messages(record.states, record.commands, record.events, scenario_yaml,
                                 record.estimates, [record.model_description]
                                 if record.model_description else [])

    @classmethod
    def from_log(cls, path) -> "RunData":
        from tether_sim.logs import LogFormatError, open_log

        log = open_log(path)
        states, commands, events, estimates = [], [], [], []
        sink = {STATE_TOPIC: states, COMMAND_TOPIC: commands, EVENTS_TOPIC: events}
        descriptions: list = []
        for topic, extra in ((ESTIMATE_TOPIC, estimates), (MODEL_TOPIC, descriptions)):
            if topic in log.topics():  # output feedback only; logs since /tether/model
                sink[topic] = extra
        sequences = []  # of the commands, for their publishers
        for topic, _, sequence, msg in log.sequenced_messages(topics=list(sink)):
            sink[topic].append(msg)
            if topic == COMMAND_TOPIC:
                sequences.append(sequence)
        publishers = log.command_publishers() if COMMAND_TOPIC in sink else None
        if not states:  # a log, not a run: its error is the log's
            raise LogFormatError(f"{path}: the log holds no /tether/state message")
        try:
            data = cls.from_messages(
                states, commands, events, log.scenario_yaml(), estimates, descriptions,
                command_publishers=([publishers.of(q) for q in sequences] if publishers
                                    else None),
                integrated_node=publishers.integrated_node if publishers else "")
        except ValueError as exc:  # states of two runs, arrays of differing lengths: the log's
            raise LogFormatError(f"{path}: {exc}") from None
        data.log_complete = bool(log.complete)
        return data

    def estimate_error(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(state index, q_hat - q, q_dot_hat - q_dot) for every estimate whose step the log
        has a state of (empty arrays when the run has no estimates)."""
        if not self.estimate_step.size:
            return np.zeros(0, np.int64), np.zeros((0, len(self.coordinate_names))), \
                np.zeros((0, len(self.coordinate_names)))
        index = {int(s): i for i, s in enumerate(self.step)}
        pairs = [(k, index[int(s)]) for k, s in enumerate(self.estimate_step) if int(s) in index]
        est = np.array([k for k, _ in pairs], np.int64)
        rows = np.array([i for _, i in pairs], np.int64)
        return (rows, self.estimate_q[est] - self.q[rows],
                self.estimate_q_dot[est] - self.q_dot[rows])

    def command_state_index(self) -> np.ndarray:
        """Per command, the index of the state whose step it answers (-1: no such state)."""
        order = np.argsort(self.step, kind="stable")
        steps = self.step[order]
        pos = np.clip(np.searchsorted(steps, self.command_step), 0, max(steps.size - 1, 0))
        found = steps.size > 0 and steps[pos] == self.command_step
        return np.where(found, order[pos], -1).astype(np.int64)

    def coordinate(self, name: str) -> np.ndarray:
        return self.q[:, self.coordinate_names.index(name)]

    def rate(self, name: str) -> np.ndarray:
        return self.q_dot[:, self.coordinate_names.index(name)]

    def channel(self, name: str) -> np.ndarray:
        return self.command_values[:, self.command_channels.index(name)]

    def output(self, name: str) -> np.ndarray:
        return self.outputs[:, self.output_names.index(name)]

    def to_dataframe(self):
        """pandas DataFrame, one row per state step, columns with units (theta_rad, r_dot_m_s,
        tension_<tether>_N, energy_J, outputs, mode, cmd_<channel>, ...; the table is in
        tether_sim.analysis.dataframe). Needs pandas: pip install 'tethersim[notebook]'."""
        from tether_sim.analysis.dataframe import run_dataframe

        return run_dataframe(self)

    def events_dataframe(self):
        """pandas DataFrame, one row per event: step, time_s, kind, source, detail."""
        from tether_sim.analysis.dataframe import events_dataframe

        return events_dataframe(self)


_DESCRIPTION_FIELDS = ("model", "coordinate_names", "coordinate_units", "rate_names",
                       "rate_units", "input_names", "input_min", "input_max", "operating_point",
                       "operating_point_q", "operating_point_q_dot", "operating_point_u",
                       "operating_point_value_names", "operating_point_values")


def _description(messages: Iterable[Any], run_id: str, coordinates: tuple[str, ...]) -> dict:
    """The run's model description as a dict ({} when the log has none for these states)."""
    for m in messages:
        if (str(_get(m, "run_id", "")) == run_id
                and tuple(_get(m, "coordinate_names", ())) == coordinates):
            return {k: (_get(m, k) if isinstance(_get(m, k), str) else list(_get(m, k)))
                    for k in _DESCRIPTION_FIELDS}
    return {}


def _applied_inputs(states: list, input_names: tuple[str, ...]) -> np.ndarray:
    """(n_states, n_inputs) of the states' applied_inputs; (0, 0) when a state lacks them."""
    rows = [list(_get(m, "applied_inputs", ())) for m in states]
    if not input_names or any(len(r) != len(input_names) for r in rows):
        return np.zeros((0, 0))
    return np.array(rows, dtype=float)


def _well_formed(commands: list, input_names: tuple[str, ...]) -> tuple[list, int]:
    """(the commands with the run's channels, each once, and arrays of that length, how many
    were not): the state's input names when the log has them, else the first command's."""
    expected = tuple(input_names)
    if not expected and commands:
        expected = tuple(_get(commands[0], "channel_names"))
    names, n = set(expected), len(expected)

    def ok(m) -> bool:
        channels = tuple(_get(m, "channel_names"))
        return (len(channels) == n and set(channels) == names and len(_get(m, "values")) == n
                and len(_get(m, "saturated", _get(m, "values"))) == n)

    good = [m for m in commands if ok(m)]
    return good, len(commands) - len(good)
