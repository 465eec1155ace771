# Random tube set, seed 1: 3 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 1 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_01.yaml
tubes:
- name: tube_1
  length_m: 0.1417
  curvature_per_m: 18.42
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.0788
  curvature_per_m: 3.98
  straight_length_m: 0.0
- name: tube_3
  length_m: 0.0542
  curvature_per_m: 17.7
  straight_length_m: 0.0
