"""Every command-line argument and environment variable checked at parse time (issue 20).

Before, `replay --rate -1`, `run --timeout 0`, `--domain-id -1`, `ROS_DOMAIN_ID=abc`,
`analyze --out <a file>` ended "run failed: <Exception>" with exit 1, `replay
--wait-for-subscribers nan` waited for ever and `replay --rate 1e-300` overflowed time.sleep.
Now each is one line naming the option, exit 2, before anything starts. Also: YAML 1.2
numbers (`1e-12` was text), and partial logs marked by analyze and export (exit 4).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BASELINE_LOG = ROOT / "tests/faults/baseline_retrieval.mcap"


def _cli(*args, env=None, timeout=60):
    return subprocess.run([sys.executable, "-m", "tether_sim.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          env={**os.environ, **(env or {})})


def _one_line(proc, *needles):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tethersim: error: "), proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("argv, needle", [
    (["replay", "{log}", "--rate", "-1"], "argument --rate: '-1'"),
    (["replay", "{log}", "--rate", "nan"], "argument --rate: 'nan'"),
    (["replay", "{log}", "--rate", "inf"], "argument --rate: 'inf'"),
    (["replay", "{log}", "--rate", "1e-300"], "argument --rate: '1e-300'"),
    (["replay", "{log}", "--wait-for-subscribers", "nan"], "argument --wait-for-subscribers"),
    (["replay", "{log}", "--domain-id", "-1"], "argument --domain-id: '-1'"),
    (["run", "{scenario}", "--timeout", "-1"], "argument --timeout: '-1'"),
    (["run", "{scenario}", "--timeout", "0"], "argument --timeout: '0'"),
    (["run", "{scenario}", "--domain-id", "-1"], "argument --domain-id: '-1'"),
    (["run", "{scenario}", "--domain-id", "abc"], "argument --domain-id: 'abc'"),
    (["analyze", "{log}", "--out", "{file}"], "argument --out"),
    (["run", "{scenario}", "--out", "{file}"], "argument --out"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_a_bad_option_is_named_at_parse_time(tmp_path, argv, needle):
    afile = tmp_path / "a_file"
    afile.write_text("")
    args = [a.format(log=BASELINE_LOG, scenario=ROOT / "config/scenarios/retrieval.yaml",
                     file=afile) for a in argv]
    line = _one_line(_cli(*args), needle)
    assert "is not" in line or "is a file" in line


@pytest.mark.parametrize("command", ["run", "replay"])
@pytest.mark.parametrize("variable, value", [("ROS_DOMAIN_ID", "abc"), ("ROS_DOMAIN_ID", "999"),
                                             ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHST")])
def test_a_bad_environment_variable_is_named(command, variable, value):
    target = ROOT / "config/scenarios/retrieval.yaml" if command == "run" else BASELINE_LOG
    line = _one_line(_cli(command, target, env={variable: value}), variable)
    assert f"'{value}'" in line


@pytest.mark.parametrize("command", ["analyze", "export", "replay"])
@pytest.mark.parametrize("kind", ["fifo", "dev zero"])
def test_a_log_that_is_not_a_regular_file_is_refused_at_once(tmp_path, command, kind):
    path = Path("/dev/zero")
    if kind == "fifo":
        path = tmp_path / "log.mcap"
        os.mkfifo(path)
    extra = ["--csv", tmp_path / "t.csv"] if command == "export" else []
    _one_line(_cli(command, path, *extra, timeout=30), "not a regular file")


def test_yaml_1_2_numbers_in_a_scenario(tmp_path):
    """`1e-12` is a float by YAML 1.2; PyYAML's 1.1 rules made it the text '1e-12' and the
    scenario was refused. The run section gets an integrator with rtol and atol so written."""
    text = (ROOT / "config/scenarios/retrieval.yaml").read_text()
    assert "\nrun:\n" in text
    path = tmp_path / "tight.yaml"
    path.write_text(text.replace("\nrun:\n", "\nrun:\n  integrator: {rtol: 1e-12, atol: 1E-9}\n"))
    proc = _cli("check", path)
    assert proc.returncode == 0, proc.stderr
    from tether_base.scenario import load_scenario

    integrator = load_scenario(path).run.integrator
    assert (integrator.rtol, integrator.atol) == (1e-12, 1e-9)


# ---- partial logs -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def whole_log(tmp_path_factory):
    """A log of 2 orbits of the retrieval run in one process (about 10,600 states: several
    1 MB chunks, so a cut keeps the chunks before it)."""
    folder = tmp_path_factory.mktemp("whole")
    text = (ROOT / "config/scenarios/retrieval.yaml").read_text()
    scenario = folder / "retrieval.yaml"
    scenario.write_text(text.replace("duration_orbits: 4.0", "duration_orbits: 2.0"))
    proc = _cli("run", scenario, "--inprocess", "--quiet", "--out", folder / "runs", timeout=300)
    assert proc.returncode == 0, proc.stderr
    return next((folder / "runs").glob("*/retrieval.mcap"))


@pytest.fixture
def cut_log(tmp_path, whole_log):
    """The whole log cut at 70 % of its bytes: no footer, the end event lost."""
    path = tmp_path / "cut.mcap"
    data = whole_log.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.7)])
    return path


def test_analyze_of_a_truncated_log_marks_its_metrics_partial_and_exits_4(tmp_path, cut_log):
    from tether_base.scenario import parse_scenario
    from tether_sim.logs import open_log

    proc = _cli("analyze", cut_log, "--out", tmp_path / "a")
    assert proc.returncode == 4, proc.stderr
    assert "not closed by its writer" in proc.stderr
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["log_closed"] is False
    with pytest.warns(UserWarning):
        scenario = parse_scenario(open_log(cut_log).scenario_yaml(), "x")
    states = metrics["states"]
    assert states["expected"] == scenario.run.n_steps + 1  # the plan: the end event is lost
    assert 0 < states["in_log"] < states["expected"]
    assert states["missing"] == states["expected"] - states["in_log"]
    assert f"{states['in_log']:,} states of {states['expected']:,}" in proc.stderr


def test_analyze_of_a_whole_log_says_complete(tmp_path, whole_log):
    log = tmp_path / "whole.mcap"
    shutil.copy(whole_log, log)
    proc = _cli("analyze", log, "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["complete"] is True and metrics["states"]["missing"] == 0
    assert metrics["states"]["expected_from"] == "the sim's end event"


def test_export_of_a_truncated_log_exits_4_and_says_so(tmp_path, cut_log):
    pytest.importorskip("pandas")
    proc = _cli("export", cut_log, "--csv", tmp_path / "t.csv")
    assert proc.returncode == 4, proc.stderr
    assert "not closed by its writer" in proc.stderr
    assert (tmp_path / "t.csv").stat().st_size > 0  # what precedes the damage is kept


def test_replay_refuses_a_log_whose_state_is_not_cdr(tmp_path):
    """A `/tether/state` channel in JSON (the right type name, the ros2 profile): replay
    published its JSON bytes as TetherState and exited 0; analyze refused the same file."""
    import json as json_module

    from mcap.writer import Writer

    path = tmp_path / "json_state.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema("tether_msgs/msg/TetherState", "jsonschema", b"{}")
        channel = writer.register_channel("/tether/state", "json", schema)
        for step in range(3):
            writer.add_message(channel, log_time=step, publish_time=step, sequence=step,
                               data=json_module.dumps({"step": step}).encode())
        writer.finish()
    line = _one_line(_cli("replay", path, "--no-wait"), "/tether/state", "'json'")
    assert "CDR" in line
    assert _cli("analyze", path, "--out", tmp_path / "a").returncode == 2


def test_analyze_of_a_closed_log_short_of_states_is_partial(tmp_path):
    """What the recorder's SIGTERM leaves: a log closed properly (footer, summary) with the
    states up to the signal and no end event. Before, analyze gave metrics of 1,802 of 20,001
    states with exit 0 and nothing in metrics.json to say so."""
    from tether_base.scenario import load_scenario
    from tether_msgs_py.qos import qos_for_topic, to_rosbag2_yaml
    from tether_msgs_py.topics import TOPIC_TYPES
    from tether_sim.inprocess import run_inprocess
    from tether_sim.logs import McapLogWriter

    scenario = load_scenario(ROOT / "config/scenarios/retrieval.yaml")
    record = run_inprocess(scenario, n_steps=150)
    path = tmp_path / "short.mcap"
    with McapLogWriter(path) as writer:
        writer.add_scenario(scenario.source_yaml)
        for topic in ("/tether/state", "/tether/command", "/tether/events"):
            writer.add_topic(topic, TOPIC_TYPES[topic], to_rosbag2_yaml(qos_for_topic(topic)))
        for state in record.states[:100]:
            stamp = state["header"]["stamp"]
            writer.write_message("/tether/state", state, stamp["sec"] * 10**9 + stamp["nanosec"])
    proc = _cli("analyze", path, "--out", tmp_path / "a")
    assert proc.returncode == 4, proc.stderr
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["log_closed"] is True and metrics["complete"] is False
    expected = scenario.run.n_steps + 1  # the plan: 4 orbits of 1 s steps, plus the state at 0
    assert metrics["states"] == {"in_log": 100, "expected": expected, "missing": expected - 100,
                                 "expected_from": "the scenario (the log has no end event)"}


@pytest.mark.parametrize("argv, needle", [
    (["replay", "{log}", "--topics", ""], "argument --topics: '' is not a ROS 2 topic name"),
    (["replay", "{log}", "--topics", "not a topic!"], "argument --topics"),
    (["replay", "{log}", "--topics", "/no/such/topic", "--no-wait"], "--topics = ['/no/such"),
    (["export", "{log}", "--csv", ""], "argument --csv: an empty path"),
    (["export", "{log}", "--csv", "{tmp}"], "is a folder, not a file"),
    (["export", "{log}", "--parquet", "{file}/x.parquet"], "is not a folder that exists"),
], ids=["empty topic", "bad topic", "topic not in the log", "empty csv", "csv a folder",
        "parquet below a file"])
def test_replay_topics_and_export_files_are_named(tmp_path, argv, needle):
    """Found by the fault campaign's inputs kind: these ended 'run failed: ValueError' /
    'TypeError' / 'IsADirectoryError' with exit 1."""
    afile = tmp_path / "a_file"
    afile.write_text("")
    args = [a.format(log=BASELINE_LOG, tmp=tmp_path, file=afile) for a in argv]
    _one_line(_cli(*args), needle)


def test_sweep_out_empty_or_a_file_is_refused_at_parse_time(tmp_path):
    afile = tmp_path / "a_file"
    afile.write_text("")
    campaign = ROOT / "config/campaigns/retrieval_montecarlo.yaml"
    for out, needle in (("", "an empty path"), (str(afile), "is a file, not a folder")):
        # in tmp_path, so that an --out '' accepted would write there, not in the checkout
        proc = subprocess.run([sys.executable, "-m", "tether_sim.campaign.cli", str(campaign),
                               "--out", out], capture_output=True, text=True, timeout=60,
                              cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
        _one_line(proc, "argument --out", needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # nothing written


def test_a_zeroed_chunk_is_damage_not_an_empty_log(tmp_path):
    """The 1,000-fault draw's fault 710: 4,096 zero bytes at 0.94 % of the baseline log (inside
    its first chunk). The footer and summary are whole, so the reader used the index, which
    read the zeroed chunk as no message: replay sent 0 of 908 messages and exited 0."""
    from tether_sim.logs import LogFormatError, open_log

    data = bytearray(BASELINE_LOG.read_bytes())
    at = int(len(data) * 0.0094)
    data[at:at + 4096] = bytes(4096)
    path = tmp_path / "zeroed.mcap"
    path.write_bytes(bytes(data))
    log = open_log(path)
    assert log.complete  # the summary still counts every message
    with pytest.raises(LogFormatError, match="of the 908 messages its summary counts"):
        list(log.raw_messages())
    line = _one_line(_cli("replay", path, "--no-wait", "--domain-id", "209"), "damaged data")
    assert "908" in line
