"""Control laws, pure numpy/scipy, and their ROS 2 nodes (tether_control/nodes/).

`CONTROLLERS` is the table of built-in controllers the registry reads
(tether_base.registry.CONTROLLERS_TABLE): registry name -> import path of the plug.
"""

CONTROLLERS: dict[str, str] = {
    "lyapunov": "tether_control.nodes.lyapunov_controller:PLUG",
    "lqr": "tether_control.nodes.lqr_controller:PLUG",
    "hybrid": "tether_control.nodes.hybrid_switch:PLUG",
    "external": "tether_control.external:PLUG",
    "platform_lqr": "tether_control.nodes.platform_lqr:PLUG",
    "pumping": "tether_control.nodes.pumping:PLUG",
    "prescribed_motion": "tether_control.nodes.prescribed_motion:PLUG",
}
