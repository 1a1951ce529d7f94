name: elevator_stationkeeping_thruster_5km
description: >
  Thruster control (T_alpha, T_gamma, M_psi) of the elevator system stationkeeping at
  l1 = l2 = 5 km, offset locked, rigid tether, after 5 deg disturbances in psi, alpha and
  delta = gamma - alpha (gamma0 = 10 deg, the reading that gives the paper's 1300 m platform
  displacement). LQR on the true-anomaly linear model with the paper's typical weights and a
  degree of stability that meets its pole criterion. Modi, Bachmann & Misra 1993, sec. 5.1, Fig. 4.
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    length_profile:
      constant: [5000.0, 5000.0]
initial_state:
  psi_deg: 5.0
  alpha_deg: 5.0
  gamma_deg: 10.0
controller:
  name: lqr
  params:
    input_set: thruster
run:
  duration_orbits: 1.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: settling_time_orbits
    value: 1.0
    tolerance: 0.0
    comparison: max
    source: "Modi et al. 1993, sec. 5.1 / Fig. 4: the 5 deg disturbances are damped within about one orbit (angles below 10 % of the initial 10 deg)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 3.2: T1, T2 > 0 was checked throughout the controlled runs"
