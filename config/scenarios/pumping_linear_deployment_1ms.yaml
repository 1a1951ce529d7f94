name: pumping_linear_deployment_1ms
description: >
  Ferro Ardanuy 2017 (seed 003), sec. 3.1.1, Figs. 4-7 (after Mantri): deployment at a constant
  rate, l = l0 + l_dot t (thesis eq. 47), from the local vertical, equal masses, mass centre at
  the GEO radius 42,250 km. The tether swings out, then settles near a small negative angle as
  it lengthens, the faster deployment first. The OCR lost the two rates' values (the captions
  read "l_dot = 10^-? km/s") and the initial length: ours are 1 m/s and 10 m/s (10^-3 and
  10^-2 km/s) from l0 = 100 km (the thesis's length elsewhere). This file: 1 m/s.
model:
  name: pumping
  params:
    mass_factor: 1.0
    reference_orbit_radius_m: 42250000.0
controller:
  name: pumping
  params:
    mode: constant_rate
    rate_m_s: 1.0
initial_state:
  r_m: 42250000.0
  theta_deg: 0.0
  l_m: 100000.0
  l_dot_m_s: 1.0
run:
  duration_orbits: 6
  control_period_s: 60.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-9, max_step_s: 60.0}
expect:
  - metric: final_mean_theta_deg
    value: 0.0
    tolerance: 0.0
    comparison: max
    source: "thesis sec. 3.1.1 (after Mantri): the tether settles around a small negative angle (the lower mass is slowed, the upper pulled, as the tether lengthens)"
  - metric: final_mean_theta_deg
    value: -5.0
    tolerance: 0.0
    comparison: min
    source: "thesis sec. 3.1.1: a small negative angle (ours: within 5 deg)"
  - metric: angular_momentum_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact invariant of the model: gravity is central on each mass and the tension internal"
  - metric: energy_balance_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact balance of the model: E changes only by the reel's work"
