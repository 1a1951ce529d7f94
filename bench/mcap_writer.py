"""MCAP log writing of dict messages: µs per TetherState, our writer against mcap-ros2-support's
public `mcap_ros2.writer.Writer` (register_msgdef / write_message), in one run.

tether_sim/logs/writer.py encodes through mcap_ros2._dynamic.serialize_dynamic (private); this
entry is the measurement its comment cites for not using the public Writer. Both write the same
messages (the in-process recording of the retrieval scenario's first states) to a zstd file.

    python -m bench.mcap_writer
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from bench.inprocess_loop import _best_of


def _states(n: int) -> list[dict]:
    from tether_sim.inprocess import run_inprocess
    from tether_base.scenario import load_scenario

    record = run_inprocess(load_scenario("config/scenarios/retrieval.yaml"), n_steps=n - 1)
    return record.states


def measure(n: int = 2000) -> dict:
    from mcap_ros2.writer import Writer as PublicWriter

    from tether_msgs_py.msg_definitions import build_ros2msg_schema
    from tether_msgs_py.qos import STATE_QOS, to_rosbag2_yaml
    from tether_sim.logs import McapLogWriter

    states = _states(n)
    type_name = "tether_msgs/msg/TetherState"
    schema_text = build_ros2msg_schema(type_name)
    with tempfile.TemporaryDirectory() as tmp:
        def ours():
            path = Path(tmp) / "ours.mcap"
            with McapLogWriter(path, overwrite=True) as w:
                w.add_topic("/tether/state", type_name, to_rosbag2_yaml(STATE_QOS))
                for i, s in enumerate(states):
                    w.write_message("/tether/state", s, i)

        def public():
            with open(Path(tmp) / "public.mcap", "wb") as f:
                w = PublicWriter(f)
                schema = w.register_msgdef(type_name, schema_text)
                for i, s in enumerate(states):
                    w.write_message("/tether/state", schema, s, log_time=i, sequence=i)
                w.finish()

        t_ours, t_public = _best_of(ours, 5), _best_of(public, 5)
        from mcap.reader import make_reader

        with open(Path(tmp) / "public.mcap", "rb") as f:
            channel = next(iter(make_reader(f).get_summary().channels.values()))
    return {"mcap_write_state_us_ours": t_ours / n * 1e6,
            "mcap_write_state_us_public_writer": t_public / n * 1e6,
            # the public Writer registers channels itself, without metadata: no
            # offered_qos_profiles, which the ros2 profile requires (rosbag2 conventions)
            "mcap_public_writer_channel_metadata_keys": sorted(channel.metadata)}


def main(argv=None) -> dict:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = measure()
    for k, v in out.items():
        print(f"{k:44s} {v:.2f}" if isinstance(v, float) else f"{k:44s} {v}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
