# Random tube set, seed 4: 2 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 4 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_04.yaml
tubes:
- name: tube_1
  length_m: 0.14
  curvature_per_m: 17.28
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.0345
  curvature_per_m: 8.69
  straight_length_m: 0.0
