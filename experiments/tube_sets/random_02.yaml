# Random tube set, seed 2: 3 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 2 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_02.yaml
tubes:
- name: tube_1
  length_m: 0.1505
  curvature_per_m: 9.13
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.119
  curvature_per_m: 15.72
  straight_length_m: 0.0
- name: tube_3
  length_m: 0.0923
  curvature_per_m: 5.56
  straight_length_m: 0.0
