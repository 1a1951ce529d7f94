name: elevator_stationkeeping_offset_5km
description: >
  Offset-thruster control (F_x, T_gamma, M_psi) stationkeeping at l1 = l2 = 5 km, offset free,
  rigid tether, after the Fig. 4 disturbances (psi0 = alpha0 = 5 deg, gamma0 = 10 deg).
  Modi, Bachmann & Misra 1993, sec. 5.1.2, Fig. 6 (equilibrium in about 0.6 orbit, offset
  motion about 12 m, impulses 27 kN s F_x, 80 kN s T_gamma, 8 kN m s M_psi). The offset_thruster
  set's default weights and h = 0.5 n (tether_control.elevator_lqr), sampled-data design for
  the 10 s hold.
model:
  name: elevator
  params:
    offset: free
    # the plate's edge (its 100 m side lies along x_B); the paper's runs keep the trolley on
    # the plate, so reaching the edge ends the run instead of changing the system
    offset_limit_m: 50.0
    offset_limit_action: abort
    tether_mode: rigid
    length_profile:
      constant: [5000.0, 5000.0]
initial_state: {psi_deg: 5.0, alpha_deg: 5.0, gamma_deg: 10.0}
controller:
  name: lqr
  params: {input_set: offset_thruster, sample_period_s: 10.0}
run:
  duration_orbits: 1.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: settling_time_orbits
    value: 1.0
    tolerance: 0.0
    comparison: max
    source: "Modi et al. 1993, sec. 5.1.2 / Fig. 6: equilibrium in about 0.6 orbit"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 3.2: T1, T2 > 0 throughout the controlled runs"
  - metric: max_abs_x_m
    value: 50.0
    tolerance: 0.0
    comparison: max
    source: "the trolley stays on the station: the plate's along-track side is 100 m (Modi et al. 1993 sec. 5 data; docs/elevator_source_notes.md 1.1)"
