name: elevator_retrieval_damper_5ms
description: >
  Uncontrolled retrieval from 10 km at 5 m/s (as Fig. 10a) with the tether nutation dampers,
  K = 0, C = 10, all initial conditions zero. Modi, Bachmann & Misra 1993, sec. 5.2.2, Fig. 11:
  tether pitch held to 10 deg, post-manoeuvre tether oscillation about 1 deg after 2 orbits,
  tensions stabilised, station pitch libration reduced (~10 deg) but not removed. The paper
  states neither the damper's scaling nor what its angles are measured from. Scaling ours
  (alpha'' + C alpha' in the normalised theta form); reference "orbit": the damper works on
  each segment's pitch from the local vertical (psi + alpha, psi + gamma) and reacts on nothing
  in the system. The literal reading ("station": relative angles, reacting on the station)
  locks the tether to the station instead: the station then librates at 14 deg with a frozen
  -5.4 deg tether offset (docs/elevator.md).
model:
  name: elevator
  params:
    offset: locked
    tether_mode: rigid
    length_profile:
      crawl: {max_speed_m_s: 5.0, direction: retrieve}
    nutation_damper: {stiffness: 0.0, damping: 10.0, reference: orbit}
initial_state: {}
run:
  duration_orbits: 4.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-9, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: max_abs_gamma_deg
    value: 10.0
    tolerance: 1.0
    source: "Modi et al. 1993, sec. 5.2.2: the damper limits the tether pitch oscillations to 10 deg"
  - metric: max_abs_alpha_deg
    value: 10.0
    tolerance: 1.0
    source: "Modi et al. 1993, sec. 5.2.2: the damper limits the tether pitch oscillations to 10 deg"
  - metric: max_abs_psi_deg
    value: 10.0
    tolerance: 1.5
    source: "Modi et al. 1993, sec. 5.2.2 / Fig. 11: station pitch libration reduced to about 10 deg (Fig. 10a: 18 deg)"
  - metric: min_tension_N
    controller: any  # a requirement on whatever controls the run
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 5.2.2: the tether tensions are stabilised (no slack, unlike Fig. 10a)"
