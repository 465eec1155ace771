# Random tube set, seed 9: 2 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 9 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_09.yaml
tubes:
- name: tube_1
  length_m: 0.1307
  curvature_per_m: 6.32
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.1001
  curvature_per_m: 17.22
  straight_length_m: 0.0
