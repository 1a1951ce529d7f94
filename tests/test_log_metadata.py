"""The in-process log and the ROS recorder's log of the same scenario carry the same channels:
topic, message encoding, offered_qos_profiles metadata and schema (name, encoding, text),
byte for byte. Both come from the contract (tether_msgs_py.qos.TOPIC_QOS, to_rosbag2_yaml,
msg_definitions); a second writer of either would show here. The ROS run uses its own
ROS_DOMAIN_ID, DDS on loopback, and the runner stops every process it started.
"""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")
try:
    from tether_msgs.msg import TetherState  # noqa: F401
except ImportError:
    pytest.skip("tether_msgs is not importable (run scripts/setup.sh)", allow_module_level=True)

from mcap.reader import make_reader  # noqa: E402
from ros_helpers import domain_for, group_alive, write_scenario  # noqa: E402

from tether_msgs_py.qos import qos_for_topic, to_rosbag2_yaml  # noqa: E402

pytestmark = pytest.mark.ros


def _channels(path) -> dict[str, tuple]:
    """{topic: (message encoding, channel metadata, schema name, schema encoding, schema bytes)}"""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        out[channel.topic] = (channel.message_encoding, dict(channel.metadata), schema.name,
                              schema.encoding, bytes(schema.data))
    return out


def test_inprocess_and_ros_logs_have_identical_channels_and_schemas(tmp_path, request):
    from tether_sim.inprocess import run_inprocess
    from tether_sim.recording import write_record_log
    from tether_sim.ros_runner import run_ros
    from tether_base.scenario import load_scenario

    scenario_path = write_scenario(tmp_path / "short.yaml", 20.0)
    scenario = load_scenario(scenario_path)
    inprocess = write_record_log(run_inprocess(scenario), scenario, tmp_path / "inprocess.mcap")
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=120, progress=False)
    try:
        assert result.ok, (result.exit_codes, result.log_text("sim")[-2000:])
        ros, local = _channels(result.mcap_path), _channels(inprocess)
        assert set(ros) == set(local) == set(scenario.record_topics)
        for topic in local:
            assert ros[topic] == local[topic], topic
            # and it is the contract's QoS, not merely the same text twice
            assert local[topic][1] == {
                "offered_qos_profiles": to_rosbag2_yaml(qos_for_topic(topic))}
    finally:
        assert not [n for n, pid in result.pids.items() if group_alive(pid)]
