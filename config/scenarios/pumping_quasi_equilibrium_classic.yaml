name: pumping_quasi_equilibrium_classic
description: >
  Ferro Ardanuy 2017 (seed 003), sec. 3.1.2 and Fig. 8: the quasi-equilibrium case. Mass centre
  on a circular 8000 km orbit, libration angle 45 deg, mass factor 0.25 (lower mass a quarter of
  the upper), tether 100 km, retrieved by the classic quasi-equilibrium law (Arnold: equal masses, first order in l/r),
  open loop from t = 0 for 1.2 orbital periods. The thesis: the classic law loses the
  equilibrium around 0.8 periods, the new one holds it. Compare pumping_quasi_equilibrium.yaml
  (new law) with pumping_quasi_equilibrium_classic.yaml.
model:
  name: pumping
  params:
    mass_factor: 0.25
    reference_orbit_radius_m: 8000000.0
controller:
  name: pumping
  params:
    mode: stage
    stage_angle_deg: 45.0
    law: classic
initial_state:
  r_m: 8000000.0
  theta_deg: 45.0
  l_m: 100000.0
  l_dot_m_s: -66.70    # the exact quasi-equilibrium rate at t = 0 (the new law gives -66.70, the classic -66.18)
run:
  duration_orbits: 1.2
  control_period_s: 10.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: equilibrium_lost_time_orbits
    value: 0.8
    tolerance: 0.0
    comparison: max
    source: "thesis Fig. 8: with mass factor 0.25 the classic law loses the equilibrium around 0.8 periods (lost here: more than 5 deg from 45 deg, ours)"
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
