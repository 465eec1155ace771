tubes:
- name: tube_1
  length_m: 0.15
  curvature_per_m: 16.359618257682925
  straight_length_m: 0.0
  outer_diameter_m: 0.0024545155010124004
  inner_diameter_m: 0.0010227147920885003
  youngs_modulus_pa: 56327954318.42377
  shear_modulus_pa: 22384027454.346203
- name: tube_2
  length_m: 0.1
  curvature_per_m: 9.075138856919219
  straight_length_m: 0.0
  outer_diameter_m: 0.003730950569824458
  inner_diameter_m: 0.0029454872919666775
  youngs_modulus_pa: 57579247463.80494
  shear_modulus_pa: 22498140106.260143
- name: tube_3
  length_m: 0.07
  curvature_per_m: 4.045258914702417
  straight_length_m: 0.0
  outer_diameter_m: 0.005585528450861313
  inner_diameter_m: 0.00455117133033144
  youngs_modulus_pa: 59697956100.22967
  shear_modulus_pa: 21338125229.991608
