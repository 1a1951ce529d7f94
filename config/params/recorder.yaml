# ROS 2 parameters of the `recorder` node for the retrieval scenario.
#   python -m tether_sim.nodes.recorder_node --ros-args --params-file config/params/recorder.yaml
recorder:
  ros__parameters:
    output_path: retrieval.mcap
    overwrite: false
    topics: [/clock, /tether/state, /tether/command, /tether/events, /tether/model]
    scenario_file: config/scenarios/retrieval.yaml   # embedded in the log as metadata
    command_node: lyapunov_controller   # the only publisher of /tether/command recorded
