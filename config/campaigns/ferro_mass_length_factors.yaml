# Ferro Ardanuy 2017 (seed 003), sec. 3.3, Fig. 13: the semi-major axis's rate of change over a
# retrieval/deployment cycle (thesis eq. 52) for mass factors 0.2-1 and length factors 0.1-0.8,
# retrieval at 45 deg, deployment at -1 deg, l0 = 100 km, r0 = 8000 km. The thesis finds its
# optimum, 6.14 m/h, at mass factor 1 and length factor 0.15.
# Run: tethersim sweep config/campaigns/ferro_mass_length_factors.yaml (results: docs/pumping.md)
name: ferro_mass_length_factors
description: >
  One cycle of pumping_mission.yaml (slews between stages, libration tracking) per mass and
  length factor, then a hold; the cycle's rate of change of a (eq. 52), and the same without the
  couple's external share (what the reel alone pumped).
base_scenario: ../scenarios/pumping_mission.yaml
overrides:
  controller.params.cycles: 1
  run.duration_s: 110000.0
parameters:
  - path: model.params.mass_factor
    kind: grid
    start: 0.2
    stop: 1.0
    num: 5
  - path: controller.params.length_factor
    kind: list
    values: [0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
metrics: [cycle_rate_m_h, mean_reel_rate_m_h, cycle_delta_a_m, cycle_delta_p_m, cycle_delta_e,
          cycle_duration_s, cycle_delta_a_from_couple_m, cycle_delta_a_residual_m,
          retrieval_delta_a_m, deployment_delta_a_m, complete_cycles,
          angular_momentum_error_rel, min_tension_after_start_N]
output: ../../runs/campaigns/ferro_mass_length_factors
executor: {kind: local}
analysis:
  kind: contour
  x: model.params.mass_factor
  y: controller.params.length_factor
  z: [cycle_rate_m_h, mean_reel_rate_m_h]
