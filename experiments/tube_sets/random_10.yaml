# Random tube set, seed 10: 2 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 10 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_10.yaml
tubes:
- name: tube_1
  length_m: 0.1852
  curvature_per_m: 10.63
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.1137
  curvature_per_m: 18.54
  straight_length_m: 0.0
