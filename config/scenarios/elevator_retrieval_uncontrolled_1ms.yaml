name: elevator_retrieval_uncontrolled_1ms
description: >
  Uncontrolled retrieval of the 5 t elevator along the 10 km rigid tether of a 200 t station,
  at 1 m/s maximum crawl speed (Fig. 9 profile: exponential acceleration, constant speed,
  exponential deceleration, stop 10 m from the station). Modi, Bachmann & Misra 1993, sec. 5.2.1,
  Fig. 10. Attachment distance 60 m inferred (docs/elevator.md).
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    length_profile:
      crawl: {max_speed_m_s: 1.0, direction: retrieve}
initial_state: {}
run:
  duration_orbits: 3.2
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: manoeuvre_end_orbits
    value: 3.1
    tolerance: 0.01
    source: "Modi et al. 1993, sec. 5.2.1: retrieval at 1 m/s 'requires 3.1 orbits'"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "rigid tether stays taut through the slow retrieval (the paper reports no slack at 1 m/s)"
