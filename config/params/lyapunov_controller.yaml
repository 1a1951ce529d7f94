# ROS 2 parameters of the `lyapunov_controller` node (the one controller node under this name).
#   ros2 run tether_control lyapunov_controller --ros-args --params-file config/params/lyapunov_controller.yaml
# The law (Abel 2006: gains, limits, target) and the model it acts on come from the run: the
# runner sets run_spec to the run folder's run_spec.json; started alone, scenario_file names a
# scenario ('' = the installed retrieval scenario, Abel 2006 sec. 4.1.2). Only node-level
# settings are parameters here.
lyapunov_controller:
  ros__parameters:
    use_sim_time: true
    scenario_file: ''
    controller_name: lyapunov
    command_topic: /tether/command
