name: pumping_mission
description: >
  Orbit pumping by retrieval and deployment in quasi-equilibrium: the mission case of Ferro
  Ardanuy 2017 (seed 003), sec. 3.4. Mass centre on a circular 8000 km orbit, equal masses
  (mass factor 1), tether retrieved at the libration angle 45 deg from 100 km to 15 km (length
  factor 0.15), then deployed at -1 deg back to 100 km; two cycles. The thesis resets the
  libration angle at each switch; a tether cannot, so here a couple (thrusters on the end
  masses) slews it to the next stage's angle in 600 s (transition: slew), and the angular impulse
  and work that costs are reported beside what the reel gains. During the stages the reel also
  damps the libration about the stage's angle (ours: the open-loop law lets the second
  retrieval tumble, see pumping_mission_reel_only.yaml). The thesis's 6.14 m/h does not
  reproduce: see the expect block and docs/pumping.md.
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
    cycles: 2
    transition: slew
    slew_time_s: 600.0
    libration_feedback_bandwidth: 1.0   # ours (units of n): the law alone lets the libration drift
    taut_fraction: 0.9                  # of the tension's braking acceleration the reel may use
initial_state:
  r_m: 8000000.0
  theta_deg: 45.0
  l_m: 100000.0
  l_dot_m_s: -66.175    # the law's rate at t = 0 (-3/2 n sin cos l, thesis eq. 39): the reel runs
run:
  duration_s: 180000.0
  control_period_s: 10.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-9, max_step_s: 10.0}
expect:
  - metric: retrieval_closed_form_error_m
    value: 0.0
    tolerance: 1.0
    source: "angular-momentum bookkeeping, closed form: with theta_dot = 0 and nu_dot = n at both ends of the retrieval, M delta(h_cm) = m_r n (l0^2 - l1^2), so delta a = 2 (m_r/M)(l0^2 - l1^2)/a (602.6 m for 100 km -> 18.9 km, where the reel starts braking)"
  - metric: mean_reel_rate_m_h
    value: 0.0
    tolerance: 0.5
    source: "angular-momentum bookkeeping: a cycle that returns to its initial length with theta_dot = 0 returns the tether's angular momentum m_r l0^2 n to where it was, so H conservation leaves the mass centre's h, p (and, at e ~ 1e-4, a) where they were, apart from what the couple's external impulse adds. The thesis's 6.14 m/h (sec. 3.4, Fig. 13) does not survive that bookkeeping and is not reproduced (docs/pumping.md)"
  - metric: complete_cycles
    value: 2
    tolerance: 0
    source: "the scenario's two cycles, each back at 100 km"
  - metric: angular_momentum_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact invariant: gravity is central on each mass and the tension internal, so H changes only by the couple's impulse"
  - metric: energy_balance_error_rel
    value: 1.0e-10
    tolerance: 0.0
    comparison: max
    source: "exact balance: E changes only by the reel's and the couple's work"
  - metric: min_tension_after_start_N
    value: 0.0
    tolerance: 0.0
    comparison: min
    source: "the rigid-tether model holds only while the tether pulls (PumpingParams.taut_fraction limits the reel's outward acceleration)"
