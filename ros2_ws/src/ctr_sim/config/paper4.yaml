# Table 1 of Iyengar et al. (2020), first 4 tubes; tube 1 is the innermost.
# length_m: overall length L_i (m); curvature_per_m: pre-curvature kappa_i (1/m);
# straight_length_m: straight part at the tube base (m); 0 = curved along the whole length.
# Mechanics (Table 1 gives none; only the Cosserat model uses them, docs/cosserat.md "Provenance"):
# inner/outer_diameter_m of tubes 1-3 from the authors' released environment configuration
# (CTR-Generic-Reach-v0), tube 4's 5.8/6.4 mm assumed; youngs_modulus_pa 58 GPa and poisson_ratio 0.33,
# typical superelastic Nitinol. outer_diameter_m also sets the RViz marker widths.
tubes:
  - name: tube_1
    length_m: 0.15
    curvature_per_m: 16.0
    straight_length_m: 0.0
    outer_diameter_m: 0.0024
    inner_diameter_m: 0.001
    youngs_modulus_pa: 58.0e+9
    poisson_ratio: 0.33
  - name: tube_2
    length_m: 0.1
    curvature_per_m: 9.0
    straight_length_m: 0.0
    outer_diameter_m: 0.0038
    inner_diameter_m: 0.003
    youngs_modulus_pa: 58.0e+9
    poisson_ratio: 0.33
  - name: tube_3
    length_m: 0.07
    curvature_per_m: 4.0
    straight_length_m: 0.0
    outer_diameter_m: 0.0054
    inner_diameter_m: 0.0044
    youngs_modulus_pa: 58.0e+9
    poisson_ratio: 0.33
  - name: tube_4
    length_m: 0.02
    curvature_per_m: 2.0
    straight_length_m: 0.0
    outer_diameter_m: 0.0064
    inner_diameter_m: 0.0058
    youngs_modulus_pa: 58.0e+9
    poisson_ratio: 0.33
