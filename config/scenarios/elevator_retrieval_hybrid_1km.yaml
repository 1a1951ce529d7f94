name: elevator_retrieval_hybrid_1km
description: >
  Hybrid control during retrieval of the elevator along a 1 km rigid tether at 1 m/s (Fig. 9
  profile), offset free, zero initial disturbances: thruster set (T_alpha, T_gamma, M_psi) until
  the elevator is within 100 m of the station (start of the exponential deceleration), then the
  offset-thruster set (F_x, T_gamma, M_psi), crossfaded over 60 s.
  Modi, Bachmann & Misra 1993, sec. 5.3.2, Fig. 13.
model:
  name: elevator
  params:
    offset: free
    tether_mode: rigid
    tether_length_m: 1000.0
    length_profile:
      crawl: {max_speed_m_s: 1.0, direction: retrieve}
initial_state: {}
controller:
  name: hybrid
  params:
    threshold_l1_m: 100.0
    blend_time_s: 60.0
    offset: {offset_force_weight: 1.0e-5}   # in the paper's range 1e-5..1e-10; with 1e-9 the offset loop diverges (docs/elevator.md)
run:
  duration_orbits: 0.3
  control_period_s: 1.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 1.0}
expect:
  - metric: manoeuvre_end_orbits
    value: 0.23
    tolerance: 0.005
    source: "Modi et al. 1993, sec. 5.3.2: retrieval 'over 0.23 orbits'"
  - metric: events_switch
    value: 1
    tolerance: 0
    source: "Modi et al. 1993, sec. 5.3.2 / Fig. 13: one switch-over from thruster to offset control (issue 3 acceptance)"
