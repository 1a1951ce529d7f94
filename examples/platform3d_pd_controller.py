"""A platform3d attitude controller of your own, written from docs/protocol.md alone: a PD law
about the model's operating point, which it reads from /tether/model (nothing copied from the
simulator's source).

    tethersim run config/scenarios/platform_transient_lqr.yaml --controller-node platform_pd
    python examples/platform3d_pd_controller.py                    # second terminal
(same ROS_DOMAIN_ID in both, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)

Each platform angle gets its own torque: pitch theta (torque about eta), roll phi (xi), yaw psi
(zeta), u = -KP (q - q_eq) - KD q_dot, clipped to the actuator's range from the description.
The tension modulation is left at 0 (the tension stays the equilibrium tension tension_eq_N).
Gains: a closed-loop frequency of about ten orbit rates on the note's 5.33e6 kg m^2 plate.
"""

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tether_msgs.msg import ActuatorCommand, ModelDescription, TetherState

KP_N_M_PER_RAD, KD_N_M_S_PER_RAD = 600.0, 1.2e5
TORQUE_OF = {"theta": "torque_pitch_Nm", "phi": "torque_roll_Nm", "psi": "torque_yaw_Nm"}


def pd_torques(q: dict, q_dot: dict, q_eq: dict, low: dict, high: dict) -> dict:
    """{channel: (value N m, clipped?)} of the law above."""
    out = {}
    for angle, channel in TORQUE_OF.items():
        raw = -KP_N_M_PER_RAD * (q[angle] - q_eq[angle]) - KD_N_M_S_PER_RAD * q_dot[angle]
        value = min(max(raw, low[channel]), high[channel])
        out[channel] = (value, value != raw)
    return out


class PlatformPdNode(Node):
    def __init__(self):
        super().__init__("platform_pd")
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub = self.create_publisher(
            ActuatorCommand, "/tether/command",
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(ModelDescription, "/tether/model", self.on_model, latched)
        self.create_subscription(TetherState, "/tether/state", self.on_state, reliable)
        self.model = None  # the description of the run this node serves

    def on_model(self, d: ModelDescription) -> None:
        if d.model != "platform3d" or not d.operating_point_q:
            self.get_logger().error(f"model {d.model!r} has no operating point to hold")
            return
        self.model = {"run_id": d.run_id,
                      "q_eq": dict(zip(d.coordinate_names, d.operating_point_q)),
                      "low": dict(zip(d.input_names, d.input_min)),
                      "high": dict(zip(d.input_names, d.input_max))}
        self.get_logger().info(f"holding {d.operating_point}")

    def on_state(self, s: TetherState) -> None:
        m = self.model
        if m is None or s.run_id != m["run_id"]:
            return  # not described yet, or another run's state
        q = dict(zip(s.coordinate_names, s.q))
        q_dot = dict(zip(s.coordinate_names, s.q_dot))
        values = pd_torques(q, q_dot, m["q_eq"], m["low"], m["high"])
        values["tension_modulation_N"] = (0.0, False)
        cmd = ActuatorCommand()
        cmd.header.stamp = s.header.stamp
        cmd.step, cmd.run_id = s.step, s.run_id
        cmd.controller, cmd.mode = "platform_pd", "hold"
        cmd.channel_names = list(s.input_names)
        cmd.values = [values[name][0] for name in s.input_names]
        cmd.saturated = [values[name][1] for name in s.input_names]
        self.pub.publish(cmd)


def main() -> None:
    rclpy.init()
    node = PlatformPdNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
