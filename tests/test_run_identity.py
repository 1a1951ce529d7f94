"""Run identity (issue 9, defect 1): runs in one domain never take each other's commands.

Pure parts (no ROS): CommandAdmission, RunMembership, run ids. Over ROS 2: two runs forced
into one domain, with nodes of the same names, both finish with their in-process numbers;
a rogue publisher answering every state with a 1e12 N tension, once with a foreign run id and
once with the run's own id from a node the wiring does not name, changes nothing and is
reported once per kind.
"""

from __future__ import annotations

import re
import sys
import textwrap
import threading

import numpy as np
import pytest

from tether_base.run_identity import RunMembership, check_run_id, new_run_id, outputs_matched
from tether_sim.core.command_admission import (FOREIGN_RUN, UNEXPECTED_PUBLISHER,
                                               CommandAdmission)


# ---- pure ------------------------------------------------------------------------------------

def test_run_ids_are_random_hex_and_checked():
    ids = {new_run_id() for _ in range(100)}
    assert len(ids) == 100 and all(re.fullmatch(r"[0-9a-f]{32}", i) for i in ids)
    assert check_run_id("run-1.a_B") == "run-1.a_B"
    for bad in ("", "x" * 65, "a b", "r\n", "é"):
        with pytest.raises(ValueError, match="1-64 characters"):
            check_run_id(bad)


def test_admission_takes_only_the_runs_id_from_the_named_node_and_reports_once_per_kind():
    adm = CommandAdmission("run-a", "lyapunov_controller")
    assert adm.admit("run-a", "lyapunov_controller") is True
    assert adm.admit("run-b", "lyapunov_controller") is False
    assert adm.admit("", "lyapunov_controller") is False  # no id at all: not this run's
    assert adm.admit("run-a", "rogue") is False
    assert adm.admit("run-a", None) is False  # a publisher the graph does not name
    assert adm.dropped == {FOREIGN_RUN: 2, UNEXPECTED_PUBLISHER: 2}
    kinds = [e.kind for e in adm.pending_events]
    assert kinds == [FOREIGN_RUN, UNEXPECTED_PUBLISHER]  # one each, not one per message
    assert "run-b" in adm.pending_events[0].detail and "rogue" in adm.pending_events[1].detail


def test_admission_without_a_controller_node_takes_any_publisher_of_the_run():
    adm = CommandAdmission("run-a", "")
    assert adm.admit("run-a", "anyone") and adm.admit("run-a", None)
    assert not adm.admit("run-x", "anyone")
    with pytest.raises(ValueError):
        CommandAdmission("")


def test_membership_serves_its_id_or_the_first_one_heard_of():
    joined = []
    fixed = RunMembership("run-a", on_join=joined.append)
    assert joined == ["run-a"]  # a given id is joined at once (peer_ready goes out)
    assert fixed.accepts("run-a") and not fixed.accepts("run-b") and not fixed.adopt("run-b")
    free = RunMembership("", on_join=joined.append)
    assert free.run_id is None and not free.accepts("")
    assert free.accepts("run-c") and joined == ["run-a", "run-c"]
    assert not free.accepts("run-a") and free.dropped == 2



def test_peer_ready_waits_until_each_writer_matched_the_readers_the_graph_shows():
    # (matched by the writer, shown in the graph) per output
    assert outputs_matched([], 0.0, 10.0)  # no outputs (the recorder): ready at once
    assert not outputs_matched([(0, 1)], 0.0, 10.0)  # the reader sees us, we do not see it yet
    assert not outputs_matched([(1, 2)], 9.9, 10.0)  # the switch matched, the recorder not yet
    assert outputs_matched([(2, 2)], 0.0, 10.0)
    assert outputs_matched([(1, 2)], 10.0, 10.0)  # an unmatchable reader does not hold the run
    assert not outputs_matched([(0, 0)], 60.0, 10.0)  # but nobody to publish to never is ready
    assert not outputs_matched([(2, 2), (0, 1)], 0.0, 10.0)

# ---- over ROS 2 ------------------------------------------------------------------------------

ros = pytest.mark.ros


def _ros_imports():
    pytest.importorskip("rclpy")
    pytest.importorskip("tether_msgs.msg")


def _final_state(log) -> dict:
    last = max(log["/tether/state"], key=lambda m: m.step)
    return {"step": int(last.step), "q": np.asarray(last.q), "q_dot": np.asarray(last.q_dot)}


def _assert_as_in_process(result, scenario_path) -> None:
    from ros_helpers import read_log

    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    assert result.ok, (result.problems, result.log_text("sim")[-1500:])
    log = read_log(result.mcap_path)
    ref = run_inprocess(load_scenario(scenario_path))
    states = log["/tether/state"]
    assert len(states) == len(ref.states)  # no state of the other run in this log
    assert len(log["/clock"]) == len(ref.states)  # one per state, the run's sim's only
    assert {m.run_id for m in states} == {result.run_id}
    assert {m.run_id for m in log["/tether/command"]} == {result.run_id}
    assert {m.run_id for m in log["/tether/events"]} == {result.run_id}
    got = _final_state(log)
    np.testing.assert_allclose(got["q"], ref.states[-1]["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got["q_dot"], ref.states[-1]["q_dot"], rtol=0, atol=1e-12)
    # the log keeps every command of the run with its publisher: the controller's are these
    commands = sorted(_commands_by_node(result.mcap_path).get("lyapunov_controller", []),
                      key=lambda m: m.step)
    assert [int(c.step) for c in commands] == [c["step"] for c in ref.commands]
    np.testing.assert_allclose([c.values for c in commands], [c["values"] for c in ref.commands],
                               rtol=0, atol=1e-9)
    applied = np.array([m.applied_inputs for m in sorted(states, key=lambda m: m.step)][1:])
    sent = np.array([c["values"] for c in ref.commands][:-1])
    np.testing.assert_allclose(applied, sent, rtol=0, atol=1e-9)  # what was integrated


def _commands_by_node(mcap_path) -> dict[str, list]:
    """The log's commands per publishing node (the recorder's publisher record)."""
    from tether_sim.logs import open_log

    log = open_log(mcap_path)
    publishers = log.command_publishers()
    assert publishers is not None and publishers.integrated_node == "lyapunov_controller"
    out: dict[str, list] = {}
    for m in log.sequenced_messages("/tether/command"):
        out.setdefault(publishers.of(m.sequence), []).append(m.message)
    return out


@ros
def test_two_runs_forced_into_one_domain_each_finish_with_their_own_numbers(tmp_path, request):
    """Same node names (sim, lyapunov_controller, recorder) in one domain, at the same time;
    different scenarios, so a command taken from the other run would change the numbers."""
    _ros_imports()
    from ros_helpers import domain_for, group_alive, write_scenario

    from tether_sim.ros_runner import run_ros

    domain = domain_for(request.node.nodeid)
    paths = [write_scenario(tmp_path / "retrieval.yaml", 150.0),
             _deployment(tmp_path / "deployment.yaml", 150.0)]
    results: dict[int, object] = {}
    errors: list[BaseException] = []

    def one(i: int) -> None:
        try:
            results[i] = run_ros(paths[i], tmp_path / f"run{i}", domain_id=domain, timeout_s=180,
                                 progress=False)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the test's thread
            errors.append(exc)

    threads = [threading.Thread(target=one, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(240)
    assert not errors, errors
    assert set(results) == {0, 1}
    try:
        assert results[0].run_id != results[1].run_id
        for i in range(2):
            _assert_as_in_process(results[i], paths[i])
    finally:
        for r in results.values():
            assert not [n for n, pid in r.pids.items() if group_alive(pid)]


def _deployment(path, duration_s: float):
    from pathlib import Path

    from ros_helpers import shortened_scenario

    repo = Path(__file__).resolve().parents[1]
    return shortened_scenario(repo / "config" / "scenarios" / "deployment.yaml", path, duration_s,
                              drop_expect=True)


_ROGUE = textwrap.dedent("""
    import sys, rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from tether_msgs.msg import ActuatorCommand, TetherState
    rclpy.init()
    node = rclpy.create_node("rogue_node")
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(ActuatorCommand, "/tether/command", QoSProfile(depth=1000))
    seen = []
    def on_state(s):
        if not seen:
            print("first state", s.step, s.run_id, flush=True)
        seen.append(1)
        for run_id in ("not-this-run", s.run_id):  # a foreign run, then the run's own id
            c = ActuatorCommand()
            c.header.stamp, c.step = s.header.stamp, s.step
            c.run_id, c.controller = run_id, "lyapunov"
            c.channel_names = list(s.input_names)
            c.values = [1e12 if n == "tension_N" else 0.0 for n in s.input_names]
            c.saturated = [False] * len(s.input_names)
            pub.publish(c)
    node.create_subscription(TetherState, "/tether/state", on_state, qos)
    print("rogue up", flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
""")


def _run_beside_a_rogue(tmp_path, request, rogue_source: str):
    """A retrieval run over ROS 2 with a rogue process (its source) in the same domain;
    returns (the run's result, its scenario path, the rogue's output)."""
    _ros_imports()
    from ros_helpers import NodeProcesses, domain_for, ros_env, write_scenario

    from tether_sim.ros_runner import run_ros

    domain = domain_for(request.node.nodeid)
    # a few seconds of wall time, so the rogue (matched by discovery, some time into the run)
    # takes part in many steps; a long command timeout: a late answer (the rogue takes CPU)
    # must not count as a fallback, only a lost one would
    scenario = write_scenario(tmp_path / "short.yaml", 8000.0, command_timeout_s=20.0)
    rogue = tmp_path / "rogue.py"
    rogue.write_text(rogue_source)
    with NodeProcesses(ros_env(domain), tmp_path / "rogue_logs") as procs:
        procs.start_command("rogue", [sys.executable, str(rogue)])
        assert procs.wait_for_log("rogue", "rogue up", 60), procs.log("rogue")
        result = run_ros(scenario, tmp_path / "run", domain_id=domain, timeout_s=180,
                         progress=False)
    return result, scenario, procs.log("rogue")


@ros
def test_a_rogue_publisher_changes_nothing_and_is_reported_once_per_kind(tmp_path, request):
    from ros_helpers import read_log

    result, scenario, _ = _run_beside_a_rogue(tmp_path, request, _ROGUE)
    _assert_as_in_process(result, scenario)
    events = read_log(result.mcap_path)["/tether/events"]
    kinds = [e.kind for e in events]
    assert kinds.count(FOREIGN_RUN) == 1 and kinds.count(UNEXPECTED_PUBLISHER) == 1, kinds
    end = next(e for e in events if e.kind == "run_complete")
    counts = dict(zip(end.value_names, end.values))
    n_states = result.steps + 1
    # the rogue answers every state it gets twice; it matches the sim's publisher by discovery,
    # some time into the run, and the sim stops counting at its end
    assert 0 < counts[f"{FOREIGN_RUN}s"] <= n_states
    assert 0 < counts[f"{UNEXPECTED_PUBLISHER}s"] <= n_states
    assert counts["clipped_commands"] == 0 and counts["rejected_commands"] == 0
    # issue 19: the recorder keeps the rogue's commands of the run too, named as its (one per
    # state at most; the recorder and the sim each match the rogue by discovery at their own
    # time, so their counts of it need not agree)
    by_node = _commands_by_node(result.mcap_path)
    assert set(by_node) == {"lyapunov_controller", "rogue_node"}, set(by_node)
    rogue = by_node["rogue_node"]
    assert 0 < len(rogue) <= n_states and {c.values[0] for c in rogue} == {1e12}


_ROGUE_STATES = textwrap.dedent("""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from tether_msgs.msg import TetherState
    rclpy.init()
    node = rclpy.create_node("rogue_states")
    pub = node.create_publisher(TetherState, "/tether/state", QoSProfile(depth=1000))
    def on_state(s):
        if s.header.frame_id == "rogue":
            return
        if s.step % 1000 == 0:
            print("answered state", s.step, flush=True)
        for step in (s.step, s.step + 1):  # the state the sim just sent, and the next one
            fake = TetherState()
            for name in TetherState.get_fields_and_field_types():
                setattr(fake, name, getattr(s, name))
            fake.header.frame_id, fake.step = "rogue", step
            fake.q = [v * 0.5 for v in s.q]  # half the separation: another command
            pub.publish(fake)
    node.create_subscription(TetherState, "/tether/state", on_state,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    print("rogue up", flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
""")


@ros
def test_states_from_another_process_with_the_runs_id_are_not_answered(tmp_path, request):
    """A process that copies the run's id onto states of its own (half the separation) must
    not get the controller to answer them: the controller and the recorder take states from
    the participant of the run's sim only."""
    result, scenario, rogue_log = _run_beside_a_rogue(tmp_path, request, _ROGUE_STATES)
    assert "answered state" in rogue_log, rogue_log  # it did take part
    _assert_as_in_process(result, scenario)  # also: the log holds the sim's states only
    assert "not from node 'sim' ignored" in result.log_text("lyapunov_controller"), \
        result.log_text("lyapunov_controller")[-2000:]


@ros
def test_a_leftover_node_serving_another_run_fails_the_run_by_name(tmp_path, request):
    """Issue 19: a node of the controller's name left over from another run (here started by
    hand with that run's id) is in the graph but answers none of this run's states. Before,
    every step waited out the timeout to the end on fallback inputs; now the run fails after
    three timeouts and 3 s, naming the node."""
    import json

    from ros_helpers import CONTROLLER_MODULE, NodeProcesses, domain_for, ros_env, write_scenario

    from tether_sim.cli import main

    domain = domain_for(request.node.nodeid)
    scenario = write_scenario(tmp_path / "s.yaml", 400.0, command_timeout_s=0.5)
    out = tmp_path / "runs"
    with NodeProcesses(ros_env(domain), tmp_path / "leftover") as procs:
        procs.start("leftover", CONTROLLER_MODULE, "-p", f"scenario_file:={scenario}",
                    "-p", "run_id:=0123456789abcdef0123456789abcdef", "-p", "use_sim_time:=true")
        assert procs.wait_for_log("leftover", "controller lyapunov on dumbbell3d", 60.0), \
            procs.log("leftover")
        code = main(["run", str(scenario), "--out", str(out), "--quiet", "--timeout", "60",
                     "--controller-node", "lyapunov_controller", "--domain-id", str(domain)])
    assert code == 1
    (folder,) = list(out.iterdir())
    assert folder.name.endswith(".failed")
    reason = (folder / "failure.txt").read_text()
    # 3 timeouts and 3 s at least (SILENT_START_*): six 0.5 s timeouts, states 0..5
    assert "controller silent at step 5" in reason, reason
    assert "node 'lyapunov_controller' is there but answered none of the first 6" in reason
    assert json.loads((folder / "metrics.json").read_text())["failed"]
