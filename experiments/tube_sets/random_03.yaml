# Random tube set, seed 3: 2 tubes, innermost first (ctr_policy.fitting.random_tubes;
# python -m ctr_policy.fitting.random_tubes --seeds 3 --out experiments/tube_sets). Curvatures 2-20 1/m, lengths 20-200 mm,
# neighbours at least 10 mm apart. Fit it: python -m ctr_policy.fit experiments/tube_sets/random_03.yaml
tubes:
- name: tube_1
  length_m: 0.154
  curvature_per_m: 19.55
  straight_length_m: 0.0
- name: tube_2
  length_m: 0.038
  curvature_per_m: 4.35
  straight_length_m: 0.0
