# Random tube set, seed 8: 3 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 8 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_08.yaml
tubes:
- name: tube_1
  length_m: 0.0784
  curvature_per_m: 15.34
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.0343
  curvature_per_m: 3.77
  straight_length_m: 0.0
- name: tube_3
  length_m: 0.0218
  curvature_per_m: 12.58
  straight_length_m: 0.0
