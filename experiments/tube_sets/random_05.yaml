# Random tube set, seed 5: 4 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 5 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_05.yaml
tubes:
- name: tube_1
  length_m: 0.1828
  curvature_per_m: 2.55
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.1314
  curvature_per_m: 12.46
  straight_length_m: 0.0
- name: tube_3
  length_m: 0.1158
  curvature_per_m: 9.32
  straight_length_m: 0.0
- name: tube_4
  length_m: 0.0778
  curvature_per_m: 14.21
  straight_length_m: 0.0
