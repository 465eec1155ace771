# Table 1 of Iyengar et al. (2020), first 4 tubes; tube 1 is the innermost.
# length_m: overall length L_i (m); curvature_per_m: pre-curvature kappa_i (1/m);
# straight_length_m: straight part at the tube base (m); 0 = curved along the whole length.
# outer_diameter_m (optional): display-only diameter (m) for the RViz markers; Table 1 gives none.
tubes:
  - name: tube_1
    length_m: 0.15
    curvature_per_m: 16.0
    straight_length_m: 0.0
  - name: tube_2
    length_m: 0.1
    curvature_per_m: 9.0
    straight_length_m: 0.0
  - name: tube_3
    length_m: 0.07
    curvature_per_m: 4.0
    straight_length_m: 0.0
  - name: tube_4
    length_m: 0.02
    curvature_per_m: 2.0
    straight_length_m: 0.0
