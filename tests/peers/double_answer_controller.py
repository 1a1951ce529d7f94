"""The example PD controller (examples/pd_tension_controller.py), answering every state twice:
its own command, then one with half the tension (issue 19, item 3). A lock-step sim integrates
the first answer of a step and counts the second stale; the log must pair each state with the
first."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))

import pd_tension_controller  # noqa: E402
from pd_tension_controller import PdTensionNode  # noqa: E402


class DoubleAnswerNode(PdTensionNode):
    def __init__(self):
        super().__init__()
        publish = self.pub.publish

        def twice(cmd):
            publish(cmd)
            cmd.values = [v / 2.0 if name == "tension_N" else v
                          for name, v in zip(cmd.channel_names, cmd.values)]
            cmd.mode = "second_answer"
            publish(cmd)

        self.pub.publish = twice


if __name__ == "__main__":
    # the example's own main, spinning this node instead of its PdTensionNode
    pd_tension_controller.PdTensionNode = DoubleAnswerNode
    pd_tension_controller.main()
