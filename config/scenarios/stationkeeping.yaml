name: stationkeeping
description: >
  Stationkeeping at 100 km after a 15 deg in-plane and out-of-plane perturbation, Lyapunov law
  with the retrieval gain set. Abel 2006, sec. 4.1.2, fig. 4.3.
  Sampled loop: the law is evaluated every 1 s and held (zero-order hold). The thesis evaluates
  it continuously; at 100 km the hold hardly matters (at 1 s the trajectory is within 0.01 deg
  and 10 m of the continuous law, the settling time within 0.0005 orbit). Converged run:
  stationkeeping_thesis.yaml (0.1 s); docs/dumbbell3d.md, "Sampled loop and continuous law".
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
  control_period_s: 1.0                  # sampled loop; converged: stationkeeping_thesis.yaml
expect:
  - metric: settling_time_orbits
    value: 1.5
    tolerance: 0.0
    comparison: max
    source: "Abel 2006, sec. 4.1.2: 'converges back towards the stability point within 1.5 orbits' (fig. 4.3); settled = |theta|, |phi| below 1.5 deg (10 % of the perturbation) for good; met by the sampled 1 s loop and by the continuous law alike (they differ by 0.0005 orbit, docs/dumbbell3d.md)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "a tether cannot push: tension >= 0 throughout"
