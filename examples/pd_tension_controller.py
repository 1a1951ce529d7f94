"""A controller of your own for TetherSim: a PD tension law as a plain rclpy node.

    tethersim run config/scenarios/retrieval.yaml --controller-node pd_controller   # terminal 1
    python examples/pd_tension_controller.py                                      # terminal 2
(same ROS_DOMAIN_ID in both, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; docs/protocol.md)

The law retrieves the dumbbell3d subsatellite to TARGET_M: the tension balances the gravity
gradient (3 m n^2 r) plus a spring and a damper on the separation, in units of the orbit rate n:
    T = m n^2 (3 r + KP (r - r_target)) + m n KD r_dot,   clipped at T >= 0 (a tether cannot push)
so r'' = -KP n^2 (r - r_target) - KD n r_dot for small libration (KD = 2 sqrt(KP): critical).
"""

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from tether_msgs.msg import ActuatorCommand, TetherState

MASS_KG, TARGET_M, KP, KD = 500.0, 1000.0, 1.0, 2.0  # the retrieval scenario's subsatellite


def pd_tension(r_m: float, r_dot_m_s: float, n_rad_s: float) -> tuple[float, bool]:
    """(tension N, clipped?) of the law above."""
    raw = (MASS_KG * n_rad_s * n_rad_s * (3.0 * r_m + KP * (r_m - TARGET_M))
           + MASS_KG * n_rad_s * KD * r_dot_m_s)
    return max(raw, 0.0), raw < 0.0


class PdTensionNode(Node):
    def __init__(self):
        super().__init__("pd_controller")
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)  # the sim's QoS
        # a deep history: at thousands of steps per second the recorder asks for re-sends of
        # what it missed, and only what is still in the history can be re-sent
        self.pub = self.create_publisher(
            ActuatorCommand, "/tether/command",
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(TetherState, "/tether/state", self.on_state, qos)
        self.run_id = None  # the run this node serves: the first one it hears of

    def on_state(self, state: TetherState) -> None:
        if self.run_id is None:
            self.run_id = state.run_id
        elif state.run_id != self.run_id:
            return  # another run in this domain: not ours to answer
        r = state.coordinate_names.index("r")
        n = state.outputs[state.output_names.index("orbit_rate_rad_s")]
        tension, clipped = pd_tension(state.q[r], state.q_dot[r], n)
        values = {"tension_N": (tension, clipped), "thrust_out_of_plane_N": (0.0, False)}
        cmd = ActuatorCommand()
        cmd.header.stamp = state.header.stamp  # the stamp and step of the state it answers
        cmd.step = state.step
        cmd.run_id = state.run_id  # the sim integrates only commands carrying its run's id
        cmd.controller, cmd.mode = "pd_tension", "retrieve"
        cmd.channel_names = list(state.input_names)  # what the model takes, from the state
        cmd.values = [values[name][0] for name in state.input_names]
        cmd.saturated = [values[name][1] for name in state.input_names]
        self.pub.publish(cmd)


def main() -> None:
    rclpy.init()
    node = PdTensionNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # Ctrl-C or the end of the run: a normal stop
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
