name: deployment
description: >
  Lyapunov-controlled deployment from 1 km to 100 km on a circular 220 km orbit, 5 deg initial
  angles, out-of-plane thrusters on. Abel 2006, sec. 4.1.2, fig. 4.2 (deployment gains of Table 1).
  Sampled loop: the law is evaluated every 1 s and held (zero-order hold). The thesis evaluates
  it continuously; the deployment is insensitive to the hold (at 1 s the trajectory is within
  0.02 deg and 31 m of the continuous law, every checked metric within 0.003 orbit or 0.1 %).
  Converged run: deployment_thesis.yaml (0.1 s); docs/dumbbell3d.md, "Sampled loop and
  continuous law".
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
  control_period_s: 1.0                  # sampled loop; converged: deployment_thesis.yaml
expect:
  - metric: time_to_target_orbits
    value: 1.4
    tolerance: 0.25
    source: "Abel 2006, sec. 4.1.2: 'approximately 1.4 orbits are required to complete the deployment' (fig. 4.2); read off the figure; here: within 1 % of the length change (tether_sim/analysis/metrics.py); met by the sampled 1 s loop and by the continuous law alike (they differ by 0.003 orbit, docs/dumbbell3d.md)"
  - metric: final_tension_nondim
    value: 3.0
    tolerance: 0.01
    source: "closed form: at rest at the target T = 3 lambda_f = 3 (Abel: 'final requirement of 3 (216N)')"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "a tether cannot push: tension >= 0 throughout"
