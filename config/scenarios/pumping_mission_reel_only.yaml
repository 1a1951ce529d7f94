name: pumping_mission_reel_only
description: >
  pumping_mission.yaml (Ferro Ardanuy 2017, sec. 3.4) with the reel as the only actuator and the
  thesis's open-loop law, as the thesis's concept has it, for one cycle and a hold: at the switch
  the deployment law starts at once and the tether librates from where it is (transition: free),
  since nothing turns it to -1 deg. The deployment then carries a swing of about +/-22 deg, and
  the semi-major axis swings with it: the libration rate's angular momentum m_r l^2 theta_dot is
  on loan to the orbit. The cycle ends with a ~ +124 m (5.2 m/h, near the thesis's 6.14 m/h);
  in the hold that follows a returns to and below its start as the swing goes on. A second
  retrieval from this swinging state tumbles the tether (measured; docs/pumping.md).
model:
  name: pumping
  params:
    mass_factor: 1.0
    reference_orbit_radius_m: 8000000.0   # P: the initial orbit's period
controller:
  name: pumping
  params:
    mode: cycle
    law: mass_factor
    retrieval_angle_deg: 45.0
    deployment_angle_deg: -1.0
    length_factor: 0.15
    cycles: 1
    transition: free
    libration_feedback_bandwidth: 0.0   # the thesis's law alone
initial_state:
  r_m: 8000000.0
  theta_deg: 45.0
  l_m: 100000.0
  l_dot_m_s: -66.175    # the law's rate at t = 0 (-3/2 n sin cos l, thesis eq. 39): the reel runs
run:
  duration_s: 210000.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: retrieval_closed_form_error_m
    value: 0.0
    tolerance: 1.0
    source: "angular-momentum bookkeeping, closed form 2 (m_r/M)(l0^2 - l1^2)/a (610.9 m for 100 km -> 15 km)"
  - metric: cycle_delta_a_m
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "the cycle ends with a gain, as the thesis's does (sec. 3.4: +6.14 m/h) ..."
  - metric: cycle_delta_a_residual_m
    value: 0.0
    tolerance: 2.0
    source: "... which the angular-momentum bookkeeping explains: the length exchange returns (0 for a cycle back at 100 km) and the libration rate's angular momentum m_r l^2 theta_dot, on loan to the orbit at the cycle's end, accounts for the gain to the residual's 2 m"
  - metric: angular_momentum_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact invariant: gravity is central on each mass and the tension internal"
  - metric: energy_balance_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact balance: E changes only by the reel's work"
