name: elevator_retrieval_uncontrolled_5ms
description: >
  Uncontrolled retrieval of the 5 t elevator along the 10 km rigid tether of a 200 t station,
  at 5 m/s maximum crawl speed (Fig. 9 profile: exponential acceleration, constant speed,
  exponential deceleration, stop 10 m from the station). Modi, Bachmann & Misra 1993, sec. 5.2.1,
  Fig. 10. Attachment distance 60 m inferred (docs/elevator.md).
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    length_profile:
      crawl: {max_speed_m_s: 5.0, direction: retrieve}
initial_state: {}
run:
  duration_orbits: 0.7
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: manoeuvre_end_orbits
    value: 0.62
    tolerance: 0.005
    source: "Modi et al. 1993, sec. 5.2.1: retrieval at 5 m/s 'completed in 0.62 orbit'"
  - metric: max_abs_psi_deg
    value: 18.0
    tolerance: 2.0
    source: "Modi et al. 1993, Fig. 10a: station pitch peaks near 18 deg (read off the figure)"
  - metric: max_abs_alpha_deg
    value: 100.0
    tolerance: 10.0
    source: "Modi et al. 1993, Fig. 10a: elevator swing of about +/-100 deg near the end (read off the figure)"
