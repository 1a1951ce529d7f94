"""Robust peers (issue 19, item 4): garbage from a process that is no peer of the run, on /clock,
/tether/events, /tether/state and /tether/command, is dropped and counted; it never crashes a
node or stalls the start. Over ROS 2, real processes."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

CLOCK_DROPPED = "a /clock message that is no valid time dropped (sec -1"
ROGUE = Path(__file__).resolve().parent / "peers" / "rogue_publisher.py"


def test_garbage_on_clock_events_and_state_is_dropped_and_the_run_completes(tmp_path, request):
    """Before: one Clock{sec: -1} killed the controller (ValueError in rclpy's TimeSource,
    exit 4), and a flood on /tether/events pushed the peers' peer_ready out of the sim's
    history of 100 (start-up timeout after 30 s). The sim starts first and the peers only once
    the flood reaches it, so their peer_ready arrive inside the flood; the controller is alive
    and answering after its first bad clock."""
    pytest.importorskip("rclpy")
    from ros_helpers import (CONTROLLER_MODULE, RECORDER_MODULE, SIM_MODULE, NodeProcesses,
                             domain_for, read_log, ros_env, write_scenario)
    from tether_base.scenario import load_scenario
    from tether_sim.ros_runner import node_parameters, write_params_files

    scenario_path = write_scenario(tmp_path / "short.yaml", 6000.0, startup_timeout_s=30.0)
    spec = load_scenario(scenario_path)
    mcap = tmp_path / "run.mcap"
    params = node_parameters(spec, str(spec.write(tmp_path / "run_spec.json")), str(mcap))
    files = write_params_files(params, tmp_path / "params")
    with NodeProcesses(ros_env(domain_for(request.node.nodeid)), tmp_path / "logs") as procs:
        procs.start_command("rogue", [sys.executable, str(ROGUE), "clock,events,state,command",
                                      "90"])
        assert procs.wait_for_log("rogue", "rogue: publishing", 30.0), procs.log("rogue")
        procs.start("sim", SIM_MODULE, "--params-file", str(files["sim"]))
        assert procs.wait_for_log("rogue", "rogue: matched events", 30.0), procs.log("rogue")
        procs.start("lyapunov_controller", CONTROLLER_MODULE, "--params-file",
                    str(files["lyapunov_controller"]))
        # the controller has its -1 s clock before the run needs it (the sim waits for both)
        assert procs.wait_for_log("lyapunov_controller", CLOCK_DROPPED, 30.0), \
            procs.log("lyapunov_controller")
        procs.start("recorder", RECORDER_MODULE, "--params-file", str(files["recorder"]))
        assert procs.wait("sim", 90) == 0, procs.log("sim")
        assert procs.wait("recorder", 30) == 0, procs.log("recorder")
        assert procs.wait("lyapunov_controller", 30) == 0, procs.log("lyapunov_controller")
        assert procs.procs["rogue"].poll() is None, "the rogue stopped before the run ended"
        sim, controller = procs.log("sim"), procs.log("lyapunov_controller")
    assert "warning: bytes on /tether/events that are no Event dropped" in sim
    assert "Traceback" not in controller + sim
    end = next(e for e in read_log(mcap)["/tether/events"] if e.kind == "run_complete")
    counts = dict(zip(end.value_names, end.values))
    assert counts["undecodable_events"] > 0 and counts["fallback_steps"] == 0
    # bytes on /tether/command that are no command: counted, never an answer, no wait longer
    # (issue 19: they counted as stale and kept the sim waiting 2 s a step once the
    # controller was gone)
    assert counts["undecodable_commands"] > 0 and counts["timeouts"] == 0
    assert counts["steps"] == spec.run.n_steps
