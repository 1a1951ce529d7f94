name: elevator_retrieval_hybrid_1km
description: >
  Hybrid control during retrieval of the elevator along a 1 km rigid tether at 1 m/s (Fig. 9
  profile), offset free, zero initial disturbances: thruster set (T_alpha, T_gamma, M_psi) until
  the elevator is within 80 m of the station, then the offset-thruster set (F_x, T_gamma, M_psi),
  crossfaded over 60 s. The paper switches at the start of the exponential deceleration
  (l1 = 100 m), but there the crawl's deceleration unloads segment 1 below zero (closed form
  T1 = -5.8 N at 100 m, back above zero at 87 m; tether_sim.models.elevator.crawl_tensions), and
  the offset actuator steers the elevator only through T1: switching at 100 m loses alpha
  (21 deg swing, 1.3 deg left at the end). Switching once T1 is back (80 m, +3.2 N) keeps T_alpha
  through the slack window.
  Modi, Bachmann & Misra 1993, sec. 5.3.2, Fig. 13.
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
      crawl: {max_speed_m_s: 1.0, direction: retrieve}
initial_state: {}
controller:
  name: hybrid
  params:
    threshold_l1_m: 80.0    # m; see the description
    blend_time_s: 60.0
    # the paper's range is 1e-5..1e-10; cheaper offset force moves the tether foot harder and
    # unloads segment 1 (min T1: -18 N with 1e-6, -266 N with 1e-7; 1e-9 diverges; docs/elevator.md)
    # near the station the offset loop wants the expensive end of the range and a fast design
    # (with the offset_thruster defaults, tuned for 5 km, 0.19 deg is left at the end)
    offset: {offset_force_weight: 1.0e-5, thruster_weight: 1.0e-6, wheel_weight: 1.0e-6,
             degree_of_stability: 2.75, schedule: interpolated}
    # gains from a table along the crawl profile instead of a Riccati design per update
    # (interpolation error <= 1e-3 of the gain, docs/elevator.md "Interpolated gain schedule";
    # the run moves by < 5e-4 deg in alpha): the same law, 4x less wall time in process
    thruster: {schedule: interpolated}
run:
  duration_orbits: 0.45   # the manoeuvre ends at 0.227 orbit; the rest shows it comes to rest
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
  - metric: final_max_abs_angle_deg
    value: 0.05
    tolerance: 0.0
    comparison: max
    source: "issue 3 acceptance: the hybrid run ends at rest (every angle below 0.05 deg after 0.22 orbit at rest)"
  - metric: min_tension_l2_N
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "Modi et al. 1993, sec. 3.2: T2 > 0 throughout (T1 is checked against the closed-form slack window in tests/test_elevator_scenarios.py)"
