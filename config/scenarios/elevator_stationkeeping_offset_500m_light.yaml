name: elevator_stationkeeping_offset_500m_light
description: >
  As Fig. 7 with a ten times lighter elevator and platform (m2 = 500 kg, m3 = 1000 kg). Modi,
  Bachmann & Misra 1993, sec. 5.1.2, Fig. 8 (all efforts smaller, offset amplitude exceeds
  20 m). Same design as Figs. 6 and 7. The at-rest tensions of this system are only 5.1 N and
  4.0 N (closed form, tether_sim.models.elevator.equilibrium_tensions), and the recovery from
  the 5 and 10 deg disturbances unloads them below zero (measured: -6.5 N), so no T > 0
  expectation is set here; docs/elevator.md.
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
    elevator_mass_kg: 500.0
    platform_mass_kg: 1000.0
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
    source: "Modi et al. 1993, sec. 5.1.2 / Fig. 8: response as in Figs. 6 and 7 (equilibrium within about one orbit)"
  - metric: max_abs_x_m
    value: 50.0
    tolerance: 0.0
    comparison: max
    source: "the trolley stays on the station: the plate's along-track side is 100 m (Modi et al. 1993 sec. 5 data; docs/elevator_source_notes.md 1.1)"
