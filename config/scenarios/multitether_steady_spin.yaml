name: multitether_steady_spin
description: >
  A symmetric four-arm system in steady spin (seed 004's interferometer idealised: rigid hub,
  massless elastic tethers, point collectors; no controller, no load). The initial state is the
  elastic equilibrium m W^2 (a + L) = EA (L - L0) / L0 at W = 0.05 rad/s (L0 = 100 m, EA = 2e4 N,
  m = 100 kg, a = 2 m: L = 100.1276596 m, T = 25.53 N); the run checks that the simulation stays
  on it for four spin periods.
model:
  name: multitether
  params: {}                      # MultiTetherParams defaults
initial_state: {}                 # the steady spin at spin_rate_rad_s
run:
  duration_orbits: 4              # spin periods (orbit_period_s = 2 pi / W)
  control_period_s: 5.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-12, max_step_s: 5.0}
expect:
  - metric: centripetal_balance_error_max
    value: 0.0
    tolerance: 1.0e-6
    comparison: max
    source: "closed form: a collector turning at W on radius a + L needs the tension m W^2 (a + L)"
  - metric: elastic_balance_error_max
    value: 0.0
    tolerance: 1.0e-6
    comparison: max
    source: "closed form: the elastic law EA (L - L0) / L0 (report eq. 17) balances m W^2 (a + L)"
  - metric: angular_momentum_relative_drift
    value: 0.0
    tolerance: 1.0e-10
    comparison: max
    source: "Newton-Euler: no external torque, |H_c| constant"
  - metric: energy_balance_relative_error
    value: 0.0
    tolerance: 1.0e-9
    comparison: max
    source: "no damping, no load: kinetic + elastic energy constant (to the integrator's tolerance)"
