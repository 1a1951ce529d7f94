name: elevator_stationkeeping_offset_500m
description: >
  Offset-thruster control (F_x, T_gamma, M_psi) stationkeeping at l1 = l2 = 500 m (1 km
  tether), offset free, rigid tether, after the Fig. 4 disturbances. Modi, Bachmann & Misra
  1993, sec. 5.1.2, Fig. 7 (|M_psi| < 0.001 N m, controllable without the CMG; T_gamma and F_x
  smaller than in Fig. 6). Same design as Fig. 6 (the offset_thruster defaults, sampled-data
  design for the 10 s hold).
model:
  name: elevator
  params:
    offset: free
    # the plate's edge (its 100 m side lies along x_B); the paper's runs keep the trolley on
    # the plate, so reaching the edge ends the run instead of changing the system
    offset_limit_m: 50.0
    offset_limit_action: abort
    tether_mode: rigid
    tether_length_m: 1000.0
    length_profile:
      constant: [500.0, 500.0]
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
    source: "Modi et al. 1993, sec. 5.1.2 / Fig. 7: response as in Fig. 6 (equilibrium within about one orbit)"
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
