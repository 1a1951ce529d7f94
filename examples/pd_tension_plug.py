"""The same PD tension law in process: a ControllerPlug a scenario names by import path.

    controller: {name: "pd_tension_plug:CONTROLLER"}     (with examples/ on PYTHONPATH)

`tethersim run --inprocess` then builds it like a built-in controller, and over ROS 2 the
runner starts it in the generic scenario_controller node. The law itself is the one of
pd_tension_controller.py (imported, not copied), so both paths give the same numbers.
"""

import numpy as np

from pd_tension_controller import pd_tension
from tether_base.controller import ORBIT_RATE_OUTPUT, Command, ControllerBase
from tether_base.wiring import ControllerPlug
from tether_control.nodes.scenario_controller import scenario_controller_node

R_INDEX = 2  # dumbbell3d coordinates: theta, phi, r


class PdTension(ControllerBase):  # the members callers use, with their defaults
    name = "pd_tension"
    channel_names = ("tension_N", "thrust_out_of_plane_N")

    def command(self, observation) -> Command:
        tension, clipped = pd_tension(observation.q[R_INDEX], observation.q_dot[R_INDEX],
                                      observation.output(ORBIT_RATE_OUTPUT))
        return Command(self.channel_names, np.array([tension, 0.0]),
                       np.array([clipped, False]), "retrieve")


CONTROLLER = ControllerPlug(
    name="pd_tension", build=lambda params, model, context: PdTension(),
    nodes=lambda params, model, context: [scenario_controller_node("pd_controller")])
