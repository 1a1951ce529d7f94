# ROS 2 parameters of the `lyapunov_controller` node for the retrieval scenario
# (Abel 2006, sec. 4.1.2: 500 kg subsatellite, 100 km -> 1 km, circular 220 km orbit).
#   python -m tether_control.nodes.lyapunov_controller --ros-args --params-file config/params/lyapunov_controller.yaml
# The node has no model: mass and mean motion are given here (n = sqrt(mu / a^3) with Abel's
# mu = 6.67e-11 * 5.98e24 m^3/s^2 and a = 6,590 km). k1..k4 negative: Abel's Table 1 gains of the phase.
lyapunov_controller:
  ros__parameters:
    use_sim_time: true
    phase: retrieve
    target_length_m: 1000.0
    reference_length_m: 100000.0
    subsatellite_mass_kg: 500.0
    mean_motion_rad_s: 0.0011805527224572165
    k1: -1.0
    k2: -1.0
    k3: -1.0
    k4: -1.0
    tension_max_N: 0.0          # 0 = unlimited
    thrust_max_N: 0.0           # 0 = unlimited
    form: dimensional
    target_tolerance_m: 10.0
    command_topic: /tether/command
