name: elevator_stationkeeping_thruster_500m
description: >
  Thruster control (T_alpha, T_gamma, M_psi) stationkeeping at l1 = l2 = 500 m (1 km tether),
  offset locked, rigid tether, after the Fig. 4 disturbances (psi0 = alpha0 = 5 deg,
  gamma0 = 10 deg). Modi, Bachmann & Misra 1993, sec. 5.1, Fig. 5 ("essentially unchanged"
  response, smaller efforts). The thruster set's default h = 3.75 n drives both segments slack
  here (T down to -31 N: the at-rest tensions of a 1 km system are only 41 N / 39 N), so this
  run uses h = 1 n, the criterion's "left of -1" as the prescribed degree of stability; the
  +/-45 deg sector is then not met (continuous design: dominant pair -2.57 +/- 1.56j, 31 deg, but the tether pairs
  at -3.31 +/- 3.59j and -5.31 +/- 6.93j lie outside it). Sampled-data design for the 10 s hold.
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    tether_length_m: 1000.0
    length_profile:
      constant: [500.0, 500.0]
initial_state: {psi_deg: 5.0, alpha_deg: 5.0, gamma_deg: 10.0}
controller:
  name: lqr
  params: {input_set: thruster, degree_of_stability: 1.0, sample_period_s: 10.0}
run:
  duration_orbits: 1.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: settling_time_orbits
    value: 1.0
    tolerance: 0.0
    comparison: max
    source: "Modi et al. 1993, sec. 5.1 / Fig. 5: response essentially unchanged from Fig. 4 (damped within about one orbit)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 3.2: T1, T2 > 0 throughout the controlled runs"
