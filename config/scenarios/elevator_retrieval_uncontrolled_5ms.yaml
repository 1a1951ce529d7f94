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
  # Fig. 10a spans 0-2 orbits: the manoeuvre (0.62 orbit) and the motion following it, where the
  # paper places the +/-100 deg swing and the 2.8 kN tension peaks. 2 s sampling resolves the
  # tension spikes of the 10 m segment's swing (about 8 s wide; 10 s sampling loses 40 N).
  duration_orbits: 2.0
  control_period_s: 2.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: manoeuvre_end_orbits
    value: 0.62
    tolerance: 0.005
    source: "Modi et al. 1993, sec. 5.2.1: retrieval at 5 m/s 'completed in 0.62 orbit'"
  - metric: max_abs_psi_deg
    value: 18.0
    tolerance: 2.0
    source: "Modi et al. 1993, sec. 5.2.1: station pitch 'reaches a maximum amplitude of around 18 deg' (Fig. 10a)"
  - metric: max_abs_alpha_deg
    value: 100.0
    tolerance: 10.0
    source: "Modi et al. 1993, sec. 5.2.1: 'the elevator swings wildly (+/-100 deg) following the maneuver' (Fig. 10a)"
  - metric: max_tension_N
    value: 2800.0
    tolerance: 150.0
    source: "Modi et al. 1993, sec. 5.2.1: tensions 'with peaks reaching 2.8 kN' after the manoeuvre (Fig. 10a, 0-2 orbits); measured 2.89 kN (docs/elevator.md)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: max
    source: "Modi et al. 1993, sec. 5.2.1: the swing renders 'the tether slack at some other instants' (rigid constraint force < 0)"
  - metric: events_length_rate_jump
    value: 1
    tolerance: 0
    source: "closed form of the Fig. 9 profile: one speed jump, the stop at c l0 = 0.05 m/s (the start at t = 0 is the initial state)"
