# ROS 2 parameters of the `sim` node for the retrieval scenario (Abel 2006, sec. 4.1.2).
#   python -m tether_sim.nodes.sim_node --ros-args --params-file config/params/sim.yaml
#   ros2 run tether_sim sim_node --ros-args --params-file <share>/tether_sim/config/params/sim.yaml \
#       -p scenario_file:=<share>/tether_sim/config/scenarios/retrieval.yaml
# Relative paths are relative to the working directory (the repository root here).
# The run itself (mode, control period, duration, timeouts, fallback, the peers to wait for)
# is the scenario's, resolved by the node; a run folder's params/sim.yaml names its
# run_spec.json instead. Only node-level settings are parameters.
sim:
  ros__parameters:
    scenario_file: config/scenarios/retrieval.yaml
    startup_settle_s: 0.25      # s wall after the peers matched, before step 0
    progress_period_s: 1.0      # s wall between progress lines; 0 = none
    linger_s: 10.0              # s wall at most to wait for the last acknowledgements
