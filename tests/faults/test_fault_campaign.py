"""The fault campaign (bench/faults.py, issue 9 point 8): a short seeded draw in CI, and the
campaign's own checks shown to fail where they must.

The CI draw is `python -m bench.faults --faults 14 --seed 170 --mix ci --log
tests/faults/baseline_retrieval.mcap` (about 30 s on two cores): bad scenarios, damaged
logs, signals to the runner and the nodes, rogue publishers, bad command-line inputs. The
seed was chosen by its draw alone (every kind, several mutations, damage ops, targets) before
running it; the `inputs` kind (issue 20) joined the mix at weight 4, which keeps that draw at
two signals and two rogue publishers. Fault 1 of the first draw ran into a defect the
campaign found (L1: chunk CRCs not checked, a flipped chunk analysed silently), fixed since;
KNOWN_IN_THE_CI_DRAW lists any fault expected to fail.
The `ci` mix leaves out the full-disk kind (it needs root to mount a tmpfs): two tests run it
alone, at 200 kB (issue 9 defect 10) and at 16 kB (D10b: the reason did not reach the run
folder below ~100 kB); both fixed.
"""

from __future__ import annotations

import dataclasses
from tether_sim.core.plant import build_plant
from pathlib import Path
from types import SimpleNamespace

import pytest

from bench.faults import KINDS, MIXES, CampaignConfig, draw_fault, run_campaign
from bench.faults_base import FaultContext, Outcome
from bench.faults_procs import Finished

CI_SEED, CI_FAULTS = 170, 14
# the damaged-log faults damage this log (`python -m bench.faults --make-log PATH` made it), so
# each one hits the same bytes in every CI run; a fresh run's log differs in every byte
BASELINE_LOG = Path(__file__).with_name("baseline_retrieval.mcap")
# fault index -> the defect it runs into today (bench/faults_*.py name them); fixed defects
# make the test fail until their entry is removed
KNOWN_IN_THE_CI_DRAW: dict[int, str] = {}  # L1 (fault 1) fixed: the reader checks chunk CRCs
RETRIEVAL = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "retrieval.yaml"


def _needs_ros():
    pytest.importorskip("rclpy")
    try:
        from tether_msgs.msg import TetherState  # noqa: F401
    except ImportError:
        pytest.skip("tether_msgs is not importable (run scripts/setup.sh)")


@pytest.mark.ros
@pytest.mark.slow
def test_the_short_draw_is_handled_as_documented(tmp_path):
    _needs_ros()
    lines = []
    results = run_campaign(CampaignConfig(CI_FAULTS, CI_SEED, MIXES["ci"], work=tmp_path,
                                          log=BASELINE_LOG), say=lines.append)
    assert {r.fault.kind for r in results} == set(MIXES["ci"]), lines
    unexpected = [line for line, r in zip(lines[2:], results) if r.failed and not r.known_defect]
    assert not unexpected, "\n".join(unexpected)
    # faults that run into a known defect fail, and only those: strict, like xfail(strict=True)
    known = {r.fault.index: r.known_defect.split(":")[0] for r in results if r.known_defect}
    assert known == KNOWN_IN_THE_CI_DRAW, "\n".join(lines)
    assert all(r.outcome.checks for r in results)  # every fault checked something


def _disk_fault(tmp_path, size_kb: int):
    from bench.faults import Fault, run_fault

    _needs_ros()
    ctx = FaultContext(tmp_path, f"disk-{tmp_path.name}")
    why_not = KINDS["disk"].unavailable(ctx)
    if why_not:
        pytest.skip(why_not)
    result = run_fault(Fault(1, "disk", {"size_kB": size_kb}), ctx)
    assert result.outcome.checks
    return result


@pytest.mark.ros
@pytest.mark.slow
def test_a_full_disk_is_reported(tmp_path):
    result = _disk_fault(tmp_path, 200)
    assert not result.failed, [c.line() for c in result.outcome.failures]


@pytest.mark.ros
def test_a_tiny_full_disk_is_reported_in_the_run_folder(tmp_path):
    """16 kB: once D10b (the reason never reached the folder below ~100 kB); fixed by taking the
    folder's space reserve first and making it two blocks."""
    result = _disk_fault(tmp_path, 16)
    assert not result.failed, [c.line() for c in result.outcome.failures]


# ---- the draw --------------------------------------------------------------------------------

def test_a_fault_is_drawn_from_its_seed_and_index_alone():
    mix = MIXES["default"]
    assert draw_fault(7, 12, mix) == draw_fault(7, 12, mix)  # --only 12 re-runs the same fault
    assert len({draw_fault(7, i, mix).describe() for i in range(1, 30)}) > 20
    assert {draw_fault(7, i, mix).kind for i in range(1, 200)} == set(mix)


# ---- the checks bite -------------------------------------------------------------------------

def _finished(code, stdout="", stderr=""):
    return Finished(["tethersim"], code, stdout, stderr, 0.1)


def test_a_traceback_or_a_wrong_exit_fails_the_bad_scenario_checks():
    from bench.faults_scenarios import check_refusal

    good = Outcome("")
    check_refusal(good, _finished(2, stderr="tethersim: error: /x/bad.yaml: run.control_period_s "
                                          "= -1.0 is not allowed\n"), "/x/bad.yaml",
                  ["run.control_period_s"], "check")
    assert good.checks and not good.failures
    traceback = Outcome("")
    check_refusal(traceback, _finished(1, stderr="Traceback (most recent call last):\n  ...\n"
                                               "ValueError: x\n"), "/x/bad.yaml", ["run"], "check")
    assert {c.name for c in traceback.failures} >= {"check: no traceback",
                                                   "check: exit code in [2]"}
    unnamed = Outcome("")
    check_refusal(unnamed, _finished(2, stderr="tethersim: error: /x/bad.yaml: invalid scenario\n"),
                  "/x/bad.yaml", ["model.params.orbit.semi_major_axis_m"], "check")
    assert [c.name for c in unnamed.failures] == [
        "check: names 'model.params.orbit.semi_major_axis_m'"]


def test_a_silent_change_of_the_numbers_fails_the_damaged_log_checks():
    from bench.faults_logs import check_analyze, check_replay

    base = {"metrics": {"max_abs_theta_deg": 5.0}, "messages": 908}
    silent = Outcome("")
    assert check_analyze(silent, _finished(0), {"max_abs_theta_deg": 55.7}, base) == "recovered"
    assert [c.name for c in silent.failures] == ["analyze: a changed result comes with a warning"]
    warned = Outcome("")
    check_analyze(warned, _finished(0, stderr="TruncatedLogWarning: ... truncated ..."),
                  {"max_abs_theta_deg": 4.0}, base)
    assert not warned.failures
    short = Outcome("")
    check_replay(short, _finished(0, stdout="replayed 400 messages in 0.01 s: ..."), base)
    assert [c.name for c in short.failures] == ["replay: exit 0 only when every message went out"]


def test_a_late_or_unnamed_refusal_fails_the_bad_input_checks(tmp_path):
    from bench.faults_inputs import _Place, check_parse_refusal

    place = _Place(tmp_path)
    good = Outcome("")
    check_parse_refusal(good, _finished(2, stderr="tethersim: error: argument --rate: 'nan' is "
                                                "not allowed: ... (see tethersim replay -h)\n"),
                        "argument --rate", place)
    assert good.checks and not good.failures
    late = Outcome("")
    check_parse_refusal(late, _finished(1, stderr="tethersim: run failed: TypeError: x\n"),
                        "argument --csv", place)
    assert {c.name for c in late.failures} == {"a bad value: exit code in [2]",
                                               "one line 'tethersim: error: ...'"}
    (place.cwd / "results.parquet").write_text("")  # a campaign run into the current folder
    wrote = Outcome("")
    check_parse_refusal(wrote, _finished(2, stderr="tethersim: error: argument --out: x\n"),
                        "argument --out", place)
    assert [c.name for c in wrote.failures] == ["nothing written"]


def test_mixed_rows_and_temporaries_fail_the_campaign_checks(tmp_path):
    import json

    import pandas as pd

    from bench.faults_campaigns import _check_one_campaign, temporaries

    (tmp_path / "campaign.json").write_text(json.dumps({"fingerprint": "aaa"}))
    one = pd.DataFrame({"case_index": [0, 1, 2], "campaign_fingerprint": ["aaa"] * 3})
    clean = Outcome("")
    _check_one_campaign(clean, one, tmp_path, "table", 3, every=True)
    assert clean.checks and not clean.failures
    mixed = pd.DataFrame({"case_index": [0, 1, 1], "campaign_fingerprint": ["aaa", "aaa", "b"]})
    bad = Outcome("")
    _check_one_campaign(bad, mixed, tmp_path, "table", 3, every=True)
    assert [c.name for c in bad.failures] == ["table: every case_index once",
                                              "table: one fingerprint, campaign.json's",
                                              "table: each of the 3 cases exactly once"]
    (tmp_path / "parts").mkdir()
    for name in ("parts/.part-1.parquet.tmp", "logs.mcap", ".reserve", "part-2.parquet"):
        (tmp_path / name).write_text("")
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / ".c0.mcap.part.part").write_text("")
    assert temporaries(tmp_path) == [".reserve", "logs/.c0.mcap.part.part",
                                     "parts/.part-1.parquet.tmp"]


def _logged(record):
    """An in-process run's messages as the log reader gives them (attributes, not dicts)."""
    states = [SimpleNamespace(**s) for s in record.states]
    commands = [SimpleNamespace(**c) for c in record.commands]
    return states, commands


def test_re_integration_finds_an_input_the_gate_would_not_pass():
    from bench.faults_reintegrate import check_applied_inputs, reintegrate
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    scenario = load_scenario(RETRIEVAL)
    scenario = dataclasses.replace(scenario,
                                   run=dataclasses.replace(scenario.run, duration_s=40.0))
    states, commands = _logged(run_inprocess(scenario))
    clean = reintegrate(scenario, states, commands)
    assert clean.problems == [] and clean.sources == {"own": 40}
    assert check_applied_inputs(scenario, states) == []

    # a run whose sim took a rogue 1e12 N tension at step 20, gate bypassed (issue 9 defect 3)
    bad_states, _ = _logged(_with_input_at(scenario, 20, [1e12, 0.0]))
    replay = reintegrate(scenario, bad_states, commands)
    assert replay.problems and replay.problems[0].startswith("step 20:"), replay
    problems = check_applied_inputs(scenario, bad_states)
    assert problems and problems[0].startswith("state 21: applied_inputs [1000000000000.0"), \
        problems


def _with_input_at(scenario, step: int, u) -> SimpleNamespace:
    """The in-process run with the input of one step replaced, gate bypassed (a defect's run)."""
    import numpy as np

    from tether_base.controller import Observation
    from tether_msgs_py.convert import state_to_dict

    model = scenario.build_model()
    plant = build_plant(scenario, model)
    controller = scenario.build_controller(model)
    states = []
    for k in range(scenario.run.n_steps + 1):
        snap = plant.snapshot()
        states.append(state_to_dict(snap))
        if k == scenario.run.n_steps:
            break
        cmd = controller.command(Observation.of(snap))
        plant.advance(np.asarray(u, float) if k == step else np.asarray(cmd.values, float))
    return SimpleNamespace(states=states, commands=[])


def test_leftover_processes_of_a_fault_are_found_and_killed(tmp_path):
    import subprocess
    import sys

    from bench.faults_procs import fault_env, marked_processes, reap_marked

    marker = f"test-{tmp_path.name}"
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"],
                             env=fault_env(marker), start_new_session=True)
    try:
        assert [p.pid for p in marked_processes(marker)] == [child.pid]
        left = reap_marked(marker, wait_s=0.3)
        assert [p.pid for p in left] == [child.pid]
        assert child.wait(10) == -9
        assert marked_processes(marker) == []
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(10)
