name: multitether_reel_in
description: >
  Reel-in with a free hub: the four tethers (inextensible, their lengths prescribed by ideal
  reels: Lagrange multipliers, report eqs. 27-31) are reeled from 100 m to 50 m over 600 s along
  a smooth (quintic) profile; nothing else acts. The angular momentum about the mass centre is
  conserved, so the spin rises from 0.05 rad/s to W0 (I_zz + 4 m (a + 100)^2) / (I_zz + 4 m (a +
  50)^2) = 0.192185 rad/s (I_zz = 1500 kg m^2, m = 100 kg, a = 2 m).
model:
  name: multitether
  params:
    tether_law: prescribed_length
    prescription:
      - {coordinate: tether_1_length, profile: {kind: smoothstep, start_value: 100.0, end_value: 50.0, start_s: 0.0, end_s: 600.0}}
      - {coordinate: tether_2_length, profile: {kind: smoothstep, start_value: 100.0, end_value: 50.0, start_s: 0.0, end_s: 600.0}}
      - {coordinate: tether_3_length, profile: {kind: smoothstep, start_value: 100.0, end_value: 50.0, start_s: 0.0, end_s: 600.0}}
      - {coordinate: tether_4_length, profile: {kind: smoothstep, start_value: 100.0, end_value: 50.0, start_s: 0.0, end_s: 600.0}}
initial_state: {}
run:
  duration_s: 700.0
  control_period_s: 5.0
  integrator: {rtol: 1.0e-12, atol: 1.0e-12, max_step_s: 5.0}
expect:
  - metric: final_spin_rate_rad_s
    value: 0.19218494
    tolerance: 1.0e-5
    comparison: abs
    source: "angular momentum: W_f = W0 (I_zz + 4 m (a + 100)^2) / (I_zz + 4 m (a + 50)^2) (rigid turning; the residual swing left by the reel-in is inside the tolerance, docs/multitether.md)"
  - metric: angular_momentum_relative_drift
    value: 0.0
    tolerance: 1.0e-10
    comparison: max
    source: "Newton-Euler: the reels are internal, no external torque"
  - metric: prescription_residual_max_m
    value: 0.0
    tolerance: 1.0e-8
    comparison: max
    source: "the prescribed lengths held to the integrator's tolerance (Baumgarte stabilisation)"
  - metric: energy_balance_relative_error
    value: 0.0
    tolerance: 1.0e-9
    comparison: max
    source: "the reels' work (constraint forces, eq. 31) is the kinetic energy gained"
