# Random tube set, seed 6: 4 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 6 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_06.yaml
tubes:
- name: tube_1
  length_m: 0.0897
  curvature_per_m: 18.24
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.0516
  curvature_per_m: 8.17
  straight_length_m: 0.0
- name: tube_3
  length_m: 0.0355
  curvature_per_m: 18.9
  straight_length_m: 0.0
- name: tube_4
  length_m: 0.0207
  curvature_per_m: 18.4
  straight_length_m: 0.0
