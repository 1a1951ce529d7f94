name: elevator_retrieval_thruster_5ms
description: >
  Thruster-controlled retrieval of the elevator from the platform end of the 10 km rigid tether
  at 5 m/s (Fig. 9 profile), offset locked, from 5 deg disturbances in psi and alpha; LQR gains
  rescheduled every 5 steps, then every step in the deceleration phase. Degree of stability
  h = 1 n: the default 3.75 n (which meets the +/-45 deg sector at 5/5 km) commands 2.7 kN on the
  10 m platform segment at the start and drives T1 negative (docs/elevator.md).
  Modi, Bachmann & Misra 1993, sec. 5.3.1, Fig. 12.
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    length_profile:
      crawl: {max_speed_m_s: 5.0, direction: retrieve}
initial_state:
  psi_deg: 5.0
  alpha_deg: 5.0
controller:
  name: lqr
  params:
    input_set: thruster
    degree_of_stability: 1.0
run:
  duration_orbits: 0.7
  control_period_s: 1.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 1.0}
expect:
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 3.2 and 5.3: T1, T2 > 0 throughout the controlled retrieval"
  - metric: settling_time_orbits
    value: 1.0
    tolerance: 0.0
    comparison: max
    source: "issue 3 acceptance: controlled runs damp the 5 deg disturbances within about one orbit"
  - metric: final_max_abs_angle_deg
    value: 0.5
    tolerance: 0.0
    comparison: max
    source: "Modi et al. 1993, Fig. 12: 'fully at rest at the end' (read here as every angle below 0.5 deg)"
