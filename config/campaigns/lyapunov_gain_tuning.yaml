# Abel 2006, sec. 4.1.2 and appendix J: the Lyapunov gains K1, K2, K3 found by minimising the
# cost of eq. 4.28 with MATLAB's fminsearch (Nelder-Mead),
#     J = int [ Q1 (lambda_d - lambda)^2 + R T^2 + Q2 (theta_d - theta)^2 ] dtau,
# lambda = r / L, T in units of m n^2 L, tau = n t (eq. 4.1), theta_d = 0, lambda_d the target.
# K4 comes from the second cost (eq. 4.29, the out-of-plane angle and the thrust) and is held
# at Table 1's 1.8659 here. The weights Q1, R, Q2 are not legible in the thesis's text: ours are
# Q1 = 1, R = 0.01, Q2 = 1, chosen so that the three terms are of one order at Table 1's gains.
# The search starts from Table 1's retrieval gains; tether_sim/campaign/metrics.py defines the
# three integrals (ise_length_nondim, ise_tension_nondim, ise_theta_rad2).
# Run: tethersim sweep config/campaigns/lyapunov_gain_tuning.yaml (results: docs/campaigns.md)
name: lyapunov_gain_tuning
description: >
  Retrieval of retrieval.yaml (100 km to 1 km, circular orbit, law sampled every 1 s, 4 orbits):
  K1, K2, K3 by Nelder-Mead over Abel's eq. 4.28, from Table 1's retrieval set.
kind: optimize
base_scenario: ../scenarios/retrieval.yaml
overrides:
  controller.params.k4: 1.8659
optimize:
  variables:
    - {path: controller.params.k1, initial: 0.93, lower: 0.0}
    - {path: controller.params.k2, initial: 0.0002, lower: 0.0}
    - {path: controller.params.k3, initial: 2.85, lower: 0.0}
  cost:
    - {metric: ise_length_nondim, weight: 1.0}
    - {metric: ise_tension_nondim, weight: 0.01}
    - {metric: ise_theta_rad2, weight: 1.0}
  max_evaluations: 150
  xatol: 1.0e-3
  fatol: 1.0e-5
metrics: [ise_length_nondim, ise_tension_nondim, ise_theta_rad2, time_to_target_orbits,
          max_abs_theta_deg, max_tension_N]
output: ../../runs/campaigns/lyapunov_gain_tuning
