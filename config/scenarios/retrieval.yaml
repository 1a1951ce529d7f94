name: retrieval
description: >
  Lyapunov-controlled retrieval of a 500 kg subsatellite from 100 km to 1 km on a circular
  220 km orbit, with 5 deg initial in-plane and out-of-plane angles, out-of-plane thrusters on.
  Abel 2006, sec. 4.1.2, fig. 4.1 and appendix C (retrieval gains of Table 1).
  Sampled loop: the law is evaluated every 1 s and held (zero-order hold), the period `make demo`
  runs over ROS 2 (21,289 steps, about 10 s). The thesis evaluates its law continuously; at 1 s
  the hold retards the late retrieval (peak in-plane angle +0.5 deg, separation undershoot to
  185 m against 228 m, in-plane angle at 4 orbits 5.4 deg against 1.7 deg). The thesis's fig. 4.1
  is reproduced at a converged period by retrieval_thesis.yaml (0.1 s); docs/dumbbell3d.md,
  "Sampled loop and continuous law", has the convergence table.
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
  control_period_s: 1.0                  # sampled loop (demo speed); converged: retrieval_thesis.yaml
  mode: lockstep
  command_timeout_s: 2.0
  fallback: hold_last
expect:
  - metric: time_to_target_orbits
    value: 1.5
    tolerance: 0.25
    source: "Abel 2006, sec. 4.1.2: 'retrieved around 1.5 orbits' (fig. 4.1); read off the figure; here: within 1 % of the length change (tether_sim/analysis/metrics.py); met by the sampled 1 s loop and by the continuous law alike (they differ by 0.003 orbit, docs/dumbbell3d.md)"
  - metric: initial_tension_nondim
    value: 3.92
    tolerance: 0.01
    source: "closed form T = 3 lambda + K1 (lambda - lambda_f) at rest (Abel eq. 4.25); thesis reads 'about 4'; the first command, from the initial state: the same for every control period"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "a tether cannot push: tension >= 0 throughout"
