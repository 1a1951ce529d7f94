name: deployment_thesis
description: >
  Abel 2006, fig. 4.2, as the thesis computes it: the deployment of deployment.yaml (1 km to
  100 km, circular 220 km orbit, 5 deg initial angles, out-of-plane thrusters on, deployment
  gains of Table 1) with the law sampled every 0.1 s instead of 1 s. The thesis evaluates the
  law continuously inside its Simulink model (appendix F); at 0.1 s the trajectory is within
  0.003 deg and 4 m of the continuous law. Convergence table: docs/dumbbell3d.md, "Sampled
  loop and continuous law"; checked by tests/test_lyapunov_sampling.py.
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
  theta_deg: 5.0
  phi_deg: 5.0
  r_m: 1000.0
controller:
  name: lyapunov
  params:
    phase: deploy
    target_length_m: 100000.0
    reference_length_m: 100000.0
run:
  duration_orbits: 4.0
  control_period_s: 0.1                  # converged to the thesis's continuous law (see above)
expect:
  - metric: time_to_target_orbits
    value: 1.4
    tolerance: 0.25
    source: "Abel 2006, sec. 4.1.2: 'approximately 1.4 orbits are required to complete the deployment' (fig. 4.2); read off the figure; here: within 1 % of the length change (tether_sim/analysis/metrics.py); continuous law"
  - metric: final_tension_nondim
    value: 3.0
    tolerance: 0.01
    source: "Abel 2006, sec. 4.1.2: 'final requirement of 3 (216N)' (fig. 4.2); closed form T = 3 lambda_f at rest at the target (eq. 4.25)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Abel 2006, appendix F: the tension block keeps the tension >= 0 (a tether cannot push)"
