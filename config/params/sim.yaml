# ROS 2 parameters of the `sim` node for the retrieval scenario (Abel 2006, sec. 4.1.2).
#   python -m tether_sim.nodes.sim_node --ros-args --params-file config/params/sim.yaml
#   ros2 run tether_sim sim_node --ros-args --params-file <share>/tether_sim/config/params/sim.yaml \
#       -p scenario_file:=<share>/tether_sim/config/scenarios/retrieval.yaml
# Relative paths are relative to the working directory (the repository root here).
# 0 / '' / negative real_time_factor: take the scenario's value (see tether_sim/nodes/sim_node.py).
sim:
  ros__parameters:
    scenario_file: config/scenarios/retrieval.yaml
    mode: ""                    # lockstep | free_run; '' = the scenario's (lockstep)
    control_period_s: 0.0       # s; 0 = the scenario's (1 s)
    duration_s: 0.0             # s of sim time; 0 = the scenario's (4 orbits)
    command_timeout_s: 0.0      # s wall; 0 = the scenario's (2 s)
    real_time_factor: -1.0      # free_run pace; 0 = as fast as possible; negative = the scenario's
    startup_timeout_s: 0.0      # s wall; 0 = the scenario's (30 s)
    fallback: ""                # hold_last | zero | abort; '' = the scenario's (hold_last)
    wait_for_subscribers: [lyapunov_controller, recorder]
    controller_node: lyapunov_controller
