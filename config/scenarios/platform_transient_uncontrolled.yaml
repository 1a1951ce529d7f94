name: platform_transient_uncontrolled
description: >
  Space platform with a tethered subsatellite (engineering note in seed 002, numerical example:
  M = 10 t, m = 100 kg, I_xi = I_eta = 5.33e6 kg m^2, I_zeta = 2 I_xi, omega = 1.1068e-3 rad/s,
  l_c = 100 m, h1 = -20 m, h2 = 0), started from the note's initial conditions of Figs. 4-5:
  tether length 105 m (eps = 0.05), length rate 5.5e-3 m/s, 0.05 rad in every variational angle
  and 5.5e-5 rad/s in every angle rate (all 0.05 in the note's nondimensional units), with no
  controller: the tension held at its stationkeeping value (zero modulation) and no torques.
  The open loop is unstable (linearization: in-plane +1.731 and +1.265, out-of-plane +1.415 in
  units of omega; docs/platform3d.md), so the run shows the divergence the note's LQR removes,
  over a quarter orbit, before the roll leaves the range the Euler angles are used in.
model:
  name: platform3d
  params: {}                      # the note's example (Platform3DParams defaults)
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
  duration_orbits: 0.25
  control_period_s: 10.0
  integrator: {rtol: 1.0e-11, atol: 1.0e-11, max_step_s: 10.0}
expect:
  - metric: energy_relative_drift
    value: 1.0e-9
    tolerance: 0.0
    comparison: max
    source: "unforced (held tension, no torque): the Jacobi integral H + T l is conserved (docs/platform3d.md, Integrals)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0364764
    tolerance: 1.0e-6
    source: "zero modulation holds the stationkeeping tension of the nonlinear equilibrium, 3 m omega^2 (l_c - h1 sin theta_eq) = 0.036476 N (docs/platform3d.md)"
  - metric: min_attitude_margin
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "the run stays inside the range of the Euler and tether angles (|phi|, |gamma| < 80 deg, l > 1 m)"
