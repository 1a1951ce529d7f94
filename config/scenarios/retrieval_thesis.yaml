name: retrieval_thesis
description: >
  Abel 2006, fig. 4.1, as the thesis computes it: the retrieval of retrieval.yaml (500 kg
  subsatellite, 100 km to 1 km, circular 220 km orbit, 5 deg initial angles, out-of-plane
  thrusters on, retrieval gains of Table 1) with the law sampled every 0.1 s instead of 1 s.
  The thesis evaluates the law continuously inside its Simulink model (appendix F); the
  zero-order hold's error is first order in the period, and at 0.1 s the whole trajectory is
  within 0.4 deg and 21 m of the continuous law (1 s: 4.4 deg and 250 m). Convergence table and
  why the demo keeps 1 s: docs/dumbbell3d.md, "Sampled loop and continuous law"; checked by
  tests/test_lyapunov_sampling.py. 212,890 control steps: about half a minute with
  --inprocess, about 2 minutes over ROS 2 (hence not the demo).
model:
  name: dumbbell3d
  params:
    subsatellite_mass_kg: 500.0          # Abel ch. 4 nomenclature
    tether_axial_stiffness_N: 628318.5   # E A, E = 200 GPa, tether radius 1 mm (appendix C)
    reel_mode: tension                   # ideal tension-controlled reel (Lyapunov law actuator)
    orbit:
      semi_major_axis_m: 6590000.0       # 6370 km Earth radius + 220 km altitude
      eccentricity: 0.0
initial_state:
  theta_deg: 5.0
  phi_deg: 5.0
  r_m: 100000.0
controller:
  name: lyapunov
  params:
    phase: retrieve
    target_length_m: 1000.0
    reference_length_m: 100000.0
run:
  duration_orbits: 4.0
  control_period_s: 0.1                  # converged to the thesis's continuous law (see above)
  mode: lockstep
  command_timeout_s: 2.0
  fallback: hold_last
expect:
  - metric: time_to_target_orbits
    value: 1.5
    tolerance: 0.25
    source: "Abel 2006, sec. 4.1.2: 'retrieved around 1.5 orbits' (fig. 4.1); read off the figure; here: within 1 % of the length change (tether_sim/analysis/metrics.py); continuous law"
  - metric: initial_tension_nondim
    value: 3.92
    tolerance: 0.01
    source: "Abel 2006, eq. 4.25 at rest: closed form T = 3 lambda + K1 (lambda - lambda_f) = 3.9207 (Table 1 gains); the thesis reads 'about 4' (fig. 4.1)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Abel 2006, appendix F: the tension block keeps the tension >= 0 (a tether cannot push)"
