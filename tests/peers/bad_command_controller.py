"""The example PD controller (examples/pd_tension_controller.py) with two faults of issue 19:
at step 5 its command has wrong channel names, at step 8 one value too few; and a second node
of the same process, `rogue_commander`, sends every step, before the controller, a copy with
twice the tension and the run's id. The sim integrates neither the malformed commands (a
fallback each) nor the rogue's (not its controller); the recorder keeps all of them with
their publishers."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))

import pd_tension_controller  # noqa: E402
from pd_tension_controller import ActuatorCommand, PdTensionNode  # noqa: E402
from rclpy.node import Node  # noqa: E402

WRONG_CHANNELS_STEP, SHORT_STEP = 5, 8


class BadCommandNode(PdTensionNode):
    def __init__(self):
        super().__init__()
        self.rogue = Node("rogue_commander")
        rogue = self.rogue.create_publisher(ActuatorCommand, "/tether/command",
                                            self.pub.qos_profile)
        publish = self.pub.publish

        def faulty(cmd):
            copy = ActuatorCommand()
            copy.header, copy.step, copy.run_id = cmd.header, cmd.step, cmd.run_id
            copy.controller, copy.mode = cmd.controller, "rogue"
            copy.channel_names, copy.saturated = list(cmd.channel_names), list(cmd.saturated)
            copy.values = [2.0 * v for v in cmd.values]
            rogue.publish(copy)
            if cmd.step == WRONG_CHANNELS_STEP:
                cmd.channel_names = [f"{name}_typo" for name in cmd.channel_names]
            elif cmd.step == SHORT_STEP:
                cmd.values = list(cmd.values)[:-1]
            publish(cmd)

        self.pub.publish = faulty


if __name__ == "__main__":
    # the example's own main, spinning this node instead of its PdTensionNode
    pd_tension_controller.PdTensionNode = BadCommandNode
    pd_tension_controller.main()
