name: multitether_viscoelastic
description: >
  Viscoelastic tethers (report eq. 18, T = EA (l - l0)/l0 + C (l_dot - l0_dot), C = 30 N s/m:
  a damping ratio C / (2 sqrt(EA m / L0)) = 0.11 of the radial mode) damp a disturbance of 0.1 m
  outward and 1 m ahead on every collector of the spinning four-arm system (the tethers stay
  taut: the static stretch is 0.128 m); the energy lost is exactly the damper's work.
model:
  name: multitether
  params:
    tether_law: viscoelastic
    damping_N_s_m: 30.0
initial_state:
  radial_offset_m: 0.1
  tangential_offset_m: 1.0
run:
  duration_s: 300.0
  control_period_s: 2.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-12, max_step_s: 2.0}
expect:
  - metric: energy_balance_relative_error
    value: 0.0
    tolerance: 1.0e-9
    comparison: max
    source: "energy books: E0 - E = the integral of the damper power (T - T_elastic)(l_dot - l0_dot)"
  - metric: damper_work_J
    value: 1.0
    tolerance: 0.0
    comparison: min
    source: "the dampers dissipate most of the radial disturbance's energy (about EA 0.1^2 / (2 L0) = 1 J per tether) within the run (30 radial damping times)"
  - metric: max_slack_tethers
    value: 0.0
    tolerance: 0.0
    comparison: max
    source: "the disturbance (0.1 m) is below the static stretch (0.128 m): no tether goes slack"
  - metric: angular_momentum_relative_drift
    value: 0.0
    tolerance: 1.0e-10
    comparison: max
    source: "Newton-Euler: damping is internal"
