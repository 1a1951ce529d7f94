"""The `lyapunov_controller` node: Abel's Lyapunov tension/thrust law on /tether/state.

Run:  python -m tether_control.nodes.lyapunov_controller --ros-args --params-file lyapunov_controller.yaml

It reacts to state messages only (no timers): for each TetherState it computes the command
from msg.q, msg.q_dot and the output "orbit_rate_rad_s" with `LyapunovController.command` and
publishes an ActuatorCommand with step = state.step and header.stamp = the state's stamp, so
its output depends on the state alone. Events of the law (manoeuvre_complete) go to
/tether/events.

Parameters (flat; the node has no model, so the mass and the mean motion are required):
    phase (retrieve | deploy | stationkeep), target_length_m, reference_length_m,
    subsatellite_mass_kg (> 0), mean_motion_rad_s (> 0),
    k1..k4 (negative: the phase's Abel Table 1 value; give all four or none),
    tension_max_N, thrust_max_N (0: unlimited), form (dimensional | nondimensional),
    target_tolerance_m, command_topic (/tether/command; /tether/command/lyapunov behind a switch).

use_sim_time is rclpy's own parameter: the node's clock then follows /clock (updated between
states, see tether_base.node_runtime.HotLoop); command stamps never come from this clock.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

from tether_control.nodes.answer import StateAnswerer
from tether_msgs_py.cdr import CommandEncoder
from tether_base.node_runtime import (DEFAULT_HISTORY_DEPTH, HISTORY_DEPTH_DESCRIPTION, HotLoop,
                                     NodeParameterError, declare, hot_qos,
                                     run_controller_node, stop_signals_held)
from tether_base.wiring import ControllerPlug
from tether_msgs_py.qos import qos_for_topic, to_rclpy
from tether_msgs_py.topics import COMMAND_TOPIC, EVENTS_TOPIC, STATE_TOPIC

__all__ = ["LyapunovControllerNode", "main", "NODE_NAME", "controller_from_parameters",
           "node_parameters", "PLUG"]

NODE_NAME = "lyapunov_controller"
CONTROLLER_NAME = "lyapunov"


def _declare_parameters(node) -> dict:
    p = {}
    p["phase"] = declare(node, "phase", "retrieve", "retrieve, deploy or stationkeep")
    p["target_length_m"] = declare(node, "target_length_m", 0.0, "m, target separation r_f (> 0)",
                                   low=0.0)
    p["reference_length_m"] = declare(node, "reference_length_m", 0.0,
                                      "m, L of the nondimensionalisation (> 0)", low=0.0)
    p["subsatellite_mass_kg"] = declare(node, "subsatellite_mass_kg", 0.0,
                                        "kg, subsatellite mass m (> 0, required)", low=0.0)
    p["mean_motion_rad_s"] = declare(node, "mean_motion_rad_s", 0.0,
                                     "rad/s, mean motion n of the orbit (> 0, required)", low=0.0)
    for k in ("k1", "k2", "k3", "k4"):
        p[k] = declare(node, k, -1.0, f"gain {k.upper()} (1); negative = Abel Table 1 value "
                       "of the phase", low=-1.0)
    p["tension_max_N"] = declare(node, "tension_max_N", 0.0, "N, reel tension limit; 0 = unlimited",
                                 low=0.0)
    p["thrust_max_N"] = declare(node, "thrust_max_N", 0.0, "N, out-of-plane thrust limit; "
                                "0 = unlimited", low=0.0)
    p["form"] = declare(node, "form", "dimensional", "dimensional or nondimensional")
    p["target_tolerance_m"] = declare(node, "target_tolerance_m", 10.0,
                                      "m, |r - r_f| that counts as target reached (> 0)", low=0.0)
    p["history_depth"] = declare(node, "history_depth", DEFAULT_HISTORY_DEPTH,
                                 HISTORY_DEPTH_DESCRIPTION, low=1, high=10_000_000)
    p["command_topic"] = declare(node, "command_topic", COMMAND_TOPIC,
                                 "topic of the commands (/tether/command/lyapunov behind a switch)")
    return p


# lyapunov_params_from falls back to a model's mass and mean motion; the node has no model and
# always passes both, so this stand-in only satisfies the (eagerly evaluated) defaults.
_NO_MODEL = SimpleNamespace(params=SimpleNamespace(
    subsatellite_mass_kg=math.nan, orbit=SimpleNamespace(mean_motion_rad_s=math.nan)))


def controller_from_parameters(node_name: str, p: dict):
    """LyapunovController from the flat node parameters (errors name the parameter)."""
    from tether_control.lyapunov import LyapunovController
    from tether_control.lyapunov import lyapunov_params_from
    from tether_base.errors import ParameterError, ScenarioError
    from tether_base.validation import number

    for name in ("target_length_m", "reference_length_m", "subsatellite_mass_kg",
                 "mean_motion_rad_s", "target_tolerance_m"):
        try:  # required: the node has no model to take them from
            number(name, p[name], gt=0)
        except ParameterError as exc:
            raise NodeParameterError(node_name, name, p[name], f"required, {exc.allowed}") from None
    gains = {k: p[k] for k in ("k1", "k2", "k3", "k4")}
    given = [k for k, v in gains.items() if v >= 0]
    if given and len(given) != 4:
        missing = sorted(set(gains) - set(given))
        raise NodeParameterError(node_name, missing[0], gains[missing[0]],
                                 f"give all of k1..k4 or none (given: {given})")
    flat = {
        "phase": p["phase"],
        "target_length_m": float(p["target_length_m"]),
        "reference_length_m": float(p["reference_length_m"]),
        "subsatellite_mass_kg": float(p["subsatellite_mass_kg"]),
        "mean_motion_rad_s": float(p["mean_motion_rad_s"]),
        "tension_max_N": float(p["tension_max_N"]) if p["tension_max_N"] > 0 else math.inf,
        "thrust_max_N": float(p["thrust_max_N"]) if p["thrust_max_N"] > 0 else math.inf,
        "form": p["form"],
        "target_tolerance_m": float(p["target_tolerance_m"]),
    }
    if given:
        flat.update({k: float(v) for k, v in gains.items()})
    try:
        params = lyapunov_params_from(flat, _NO_MODEL)  # mass and mean motion given: no model
    except (ParameterError, ScenarioError) as exc:
        field = getattr(exc, "field", "")
        name = field.rsplit(".", 1)[-1] if field else "phase"
        raise NodeParameterError(node_name, name, getattr(exc, "value", None), str(exc)) from None
    return LyapunovController(params)


def node_parameters(params: dict, model) -> dict:
    """The node's parameters for a scenario's controller.params (the inverse of
    controller_from_parameters: inf -> 0 = unlimited; gains only when the scenario gives them,
    else the node takes the phase's Table 1 gains, as in process)."""
    from tether_control.lyapunov import lyapunov_params_from

    lp = lyapunov_params_from(params, model)
    out = {
        "phase": lp.phase,
        "target_length_m": float(lp.target_length_m),
        "reference_length_m": float(lp.reference_length_m),
        "subsatellite_mass_kg": float(lp.subsatellite_mass_kg),
        "mean_motion_rad_s": float(lp.mean_motion_rad_s),
        "tension_max_N": float(lp.tension_max_N) if math.isfinite(lp.tension_max_N) else 0.0,
        "thrust_max_N": float(lp.thrust_max_N) if math.isfinite(lp.thrust_max_N) else 0.0,
        "form": lp.form,
        "target_tolerance_m": float(lp.target_tolerance_m),
    }
    if lp.gains is not None:
        out.update(k1=float(lp.gains.k1), k2=float(lp.gains.k2), k3=float(lp.gains.k3),
                   k4=float(lp.gains.k4))
    return out


def _nodes(params: dict, model, context) -> list:
    from tether_base.wiring import controller_node

    return [controller_node(NODE_NAME, "tether_control", NODE_NAME, __name__,
                            node_parameters(params, model))]


def _build(params: dict, model, context=None):
    from tether_control.lyapunov import build_lyapunov

    return build_lyapunov(params, model)


# the registry entry of controller 'lyapunov' (tether_base.registry.CONTROLLERS)
PLUG = ControllerPlug(name=CONTROLLER_NAME, build=_build, nodes=_nodes)


class LyapunovControllerNode(StateAnswerer):
    def __init__(self, node, executor):
        from tether_msgs.msg import ActuatorCommand, Event, TetherState

        self.node = node
        p = _declare_parameters(node)
        self.controller = controller_from_parameters(node.get_name(), p)
        self._warm_up(p)
        self._Event = Event
        self.command_pub = node.create_publisher(ActuatorCommand, p["command_topic"],
                                                 hot_qos(qos_for_topic(COMMAND_TOPIC), p["history_depth"]))
        self.events_pub = node.create_publisher(Event, EVENTS_TOPIC, to_rclpy(qos_for_topic(EVENTS_TOPIC)))
        # states in and commands out as CDR bytes (tether_msgs_py.cdr: no message objects)
        # deep reader history: a flood from another process must not push the sim's state out
        self.state_sub = node.create_subscription(TetherState, STATE_TOPIC, self.on_state,
                                                  hot_qos(qos_for_topic(STATE_TOPIC),
                                                          p["history_depth"]), raw=True)
        self.loop = HotLoop(node, [(self.state_sub, self.on_state, True)], executor)
        self.encoder = CommandEncoder(CONTROLLER_NAME, self.controller.channel_names)
        self.source_name = CONTROLLER_NAME  # of the events this node publishes

    def _warm_up(self, p: dict) -> None:
        """Compile (or load) the numba law now, not on state 0, whose answer the sim awaits
        within its command timeout. A throwaway controller, so no one-shot event is used up."""
        scratch = controller_from_parameters(self.node.get_name(), p)
        with stop_signals_held():  # numba compiles here
            scratch.command_at((0.0, 0.0, scratch.params.reference_length_m), (0.0, 0.0, 0.0),
                               scratch.params.mean_motion_rad_s)


def main() -> None:
    run_controller_node(NODE_NAME, LyapunovControllerNode)


if __name__ == "__main__":
    main()
