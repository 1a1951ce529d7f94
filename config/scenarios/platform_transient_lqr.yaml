name: platform_transient_lqr
description: >
  The note's transient (seed 002, "Dynamics and Control of a Space Platform with a Tethered
  Subsatellite", Figs. 4-5) under its LQR with full-state feedback: tension modulation and pitch
  torque on the in-plane subsystem, roll and yaw torques on the out-of-plane one, each designed
  on the note's linearized subsystem (tether_control.platform3d_lqr; Q = I, R = I in the note's
  variables: the note prints its Figs. 2-3 study of Q and R, not the values it chose). Same
  initial conditions as platform_transient_uncontrolled: l = 105 m, 5.5e-3 m/s, 0.05 rad in every
  variational angle, 5.5e-5 rad/s in every rate. 12 h (the note's figures show 3 h), so that the
  slower out-of-plane subsystem settles too.
model:
  name: platform3d
  params: {}                      # the note's example (Platform3DParams defaults)
controller:
  name: platform_lqr
  params: {}                      # Q = I, R = I (both subsystems), h = 0, full-state feedback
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
run:
  duration_s: 43200.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-10, atol: 1.0e-10, max_step_s: 10.0}
expect:
  - metric: settling_time_ratio
    value: 1.0
    tolerance: 0.0
    comparison: min
    source: "note, Figs. 4-5: it takes much more time for the out-of-plane subsystem to reach equilibrium than for the in-plane subsystem (2 % settling band)"
  - metric: min_attitude_margin
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "the run stays inside the range of the Euler and tether angles (|phi|, |gamma| < 80 deg, l > 1 m)"
