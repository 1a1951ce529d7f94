name: platform_transient_estimator
description: >
  platform_transient_lqr with output feedback, as the note assumes: only the tether length and
  rate and the platform's pitch, roll and yaw and their rates are measured (the sim publishes
  them on /tether/measurement, here without noise); a steady-state Kalman filter (the estimator
  node) estimates the whole state from them and publishes /tether/estimate, and the LQR acts on
  the estimate. The estimate starts at the measured values and, for the unmeasured tether swing
  angles and rates, at the equilibrium (an error of 0.05 rad and 5.5e-5 rad/s); with zero noise
  it converges to the state and the response to the full-state one.
model:
  name: platform3d
  params: {}                      # the note's example (Platform3DParams defaults)
controller:
  name: platform_lqr
  params:
    feedback: estimate            # the Kalman filter's estimate (defaults: the note's measured set)
    nodes: separate               # over ROS 2: an estimator node and the LQR node
initial_state:
  delta_length_m: 5.0             # l = 105 m
  length_rate_m_s: 5.5e-3
  delta_theta_rad: 0.05
  delta_alpha_rad: 0.05
  delta_phi_rad: 0.05
  delta_psi_rad: 0.05
  delta_gamma_rad: 0.05
  theta_dot_rad_s: 5.5e-5
  alpha_dot_rad_s: 5.5e-5
  phi_dot_rad_s: 5.5e-5
  psi_dot_rad_s: 5.5e-5
  gamma_dot_rad_s: 5.5e-5
measurement:
  coordinates: [l, theta, phi, psi]   # with their rates (the note: length, platform angles)
  noise_std: {}                       # none: the estimate converges to the state
run:
  duration_s: 43200.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-10, atol: 1.0e-10, max_step_s: 10.0}
expect:
  - metric: estimate_error_final
    value: 1.0e-6
    tolerance: 0.0
    comparison: max
    source: "zero measurement noise: the estimation error obeys e_k = (I - L C) A_d e_(k-1) with every eigenvalue inside the unit circle (tether_control.estimator), so it vanishes (note's units)"
  - metric: settling_time_ratio
    value: 1.0
    tolerance: 0.0
    comparison: min
    source: "note, Figs. 4-5: the out-of-plane subsystem takes much more time to reach equilibrium (2 % settling band)"
