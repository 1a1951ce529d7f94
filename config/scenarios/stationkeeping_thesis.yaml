name: stationkeeping_thesis
description: >
  Abel 2006, fig. 4.3, as the thesis computes it: the stationkeeping run of stationkeeping.yaml
  (100 km, 15 deg in-plane and out-of-plane perturbation, retrieval gain set) with the law
  sampled every 0.1 s instead of 1 s. The thesis evaluates the law continuously inside its
  Simulink model (appendix F); at 0.1 s the trajectory is within 0.001 deg and 1 m of the
  continuous law. Convergence table: docs/dumbbell3d.md, "Sampled loop and continuous law";
  checked by tests/test_lyapunov_sampling.py.
model:
  name: dumbbell3d
  params:
    subsatellite_mass_kg: 500.0
    tether_axial_stiffness_N: 628318.5
    reel_mode: tension
    orbit:
      semi_major_axis_m: 6590000.0
      eccentricity: 0.0
initial_state:
  theta_deg: 15.0
  phi_deg: 15.0
  r_m: 100000.0
controller:
  name: lyapunov
  params:
    phase: stationkeep
    target_length_m: 100000.0
    reference_length_m: 100000.0
run:
  duration_orbits: 4.0
  control_period_s: 0.1                  # converged to the thesis's continuous law (see above)
expect:
  - metric: settling_time_orbits
    value: 1.5
    tolerance: 0.0
    comparison: max
    source: "Abel 2006, sec. 4.1.2: 'converges back towards the stability point within 1.5 orbits' (fig. 4.3); settled = |theta|, |phi| below 1.5 deg (10 % of the perturbation) for good; continuous law"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Abel 2006, appendix F: the tension block keeps the tension >= 0 (a tether cannot push)"
