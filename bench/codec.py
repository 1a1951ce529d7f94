"""CDR codec of the hot path: µs per message, encode and decode, in one run.

Two ways to turn a TetherState / ActuatorCommand into bytes and back:
- `rclpy`: the generated message object (tether_msgs_py.convert.*_to_msg) and rclpy's
  serialize_message / deserialize_message, then reading the fields a controller needs;
- `generated`: tether_msgs_py/cdr.py, layouts and decoders derived from the .msg files.
The state is the retrieval scenario's (dumbbell3d: 3 coordinates, 1 tether, 2 outputs) and the
elevator's (6 coordinates, 2 segments), the command a two-channel one.

    python -m bench.codec            # prints the table, returns the numbers to bench.run_all
"""

from __future__ import annotations

import sys
from tether_sim.core.plant import build_plant
import time

import numpy as np

SCENARIOS = {"retrieval": "config/scenarios/retrieval.yaml",
             "elevator": "config/scenarios/elevator_stationkeeping_thruster_5km.yaml"}


def _best_us(fn, loops: int, repeats: int = 7) -> float:
    """Best of `repeats` means over `loops` calls, in µs (the least disturbed by the load)."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(loops):
            fn()
        best = min(best, (time.perf_counter() - t) / loops)
    return best * 1e6


def _snapshot(path: str):
    from tether_base.scenario import load_scenario

    scenario = load_scenario(path)
    plant = build_plant(scenario)
    plant.advance(np.zeros(len(plant.model.input_names)))
    return plant.snapshot()


def measure(loops: int = 20000) -> dict:
    from tether_base.controller import Command
    from tether_msgs_py import cdr as new
    from tether_msgs_py.convert import command_to_msg, state_to_msg, time_to_ns

    try:
        from rclpy.serialization import deserialize_message, serialize_message
        from tether_msgs.msg import ActuatorCommand, TetherState
    except ImportError:  # no ROS: the codecs only
        serialize_message = None

    out: dict[str, float] = {}
    for label, path in SCENARIOS.items():
        snap = _snapshot(path)
        sec, nsec = divmod(time_to_ns(snap.time_s), 1_000_000_000)
        enc_new = new.StateEncoder(snap)
        data = enc_new.encode(snap, sec, nsec)
        # field by field, not bytes: rclpy leaves the CDR alignment padding uninitialised
        if (serialize_message is not None
                and deserialize_message(data, TetherState) != state_to_msg(snap)):
            raise RuntimeError(f"{label}: the codec's bytes are not the state rclpy encodes")
        out[f"codec_state_{label}_encode_us_generated"] = _best_us(
            lambda: enc_new.encode(snap, sec, nsec), loops)
        out[f"codec_state_{label}_decode_us_generated"] = _best_us(
            lambda: new.decode_state_inputs(data), loops)
        if serialize_message is not None:
            def rclpy_encode():
                return serialize_message(state_to_msg(snap))

            def rclpy_decode():
                m = deserialize_message(data, TetherState)
                return (m.header.stamp.sec, m.header.stamp.nanosec, m.step, m.run_id, tuple(m.q),
                        tuple(m.q_dot), list(m.output_names), tuple(m.outputs))

            out[f"codec_state_{label}_encode_us_rclpy"] = _best_us(rclpy_encode, loops // 10)
            out[f"codec_state_{label}_decode_us_rclpy"] = _best_us(rclpy_decode, loops // 10)

    names = ("tension_N", "thrust_out_of_plane_N")
    values, saturated = np.array([12.5, -0.03125]), np.array([False, True])
    run_id = "5f2b9c4e0a1d4e7f9a3b6c8d0e2f4a6b"
    cnew = new.CommandEncoder("lyapunov", names)
    data = cnew.encode(42, 5, 42, "retrieve", values, saturated, run_id)
    out["codec_command_encode_us_generated"] = _best_us(
        lambda: cnew.encode(42, 5, 42, "retrieve", values, saturated, run_id), loops)
    out["codec_command_decode_us_generated"] = _best_us(lambda: new.decode_command(data), loops)
    out["codec_clock_encode_us_generated"] = _best_us(lambda: new.encode_clock(7, 123), loops)
    if serialize_message is not None:
        cmd = Command(names, values, saturated, "retrieve")
        out["codec_command_encode_us_rclpy"] = _best_us(
            lambda: serialize_message(command_to_msg(42, 42.5, "lyapunov", cmd)), loops // 10)

        def rclpy_command_decode():
            m = deserialize_message(data, ActuatorCommand)
            return m.step, m.run_id, list(m.channel_names), tuple(m.values)

        out["codec_command_decode_us_rclpy"] = _best_us(rclpy_command_decode, loops // 10)
    return out


def main(argv=None) -> dict:
    out = measure()
    for k, v in out.items():
        print(f"{k:48s} {v:8.2f} µs")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
