# Random tube set, seed 7: 2 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 7 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_07.yaml
tubes:
- name: tube_1
  length_m: 0.0593
  curvature_per_m: 9.95
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.0392
  curvature_per_m: 18.18
  straight_length_m: 0.0
