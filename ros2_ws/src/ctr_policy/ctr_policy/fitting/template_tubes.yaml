# A tube set for `python -m ctr_policy.fit THIS_FILE --out DIR`: copy this file, put in your tubes, run it.
#   python -m ctr_policy.fit --template > my_tubes.yaml
#
# One entry per pre-curved super-elastic tube, the INNERMOST tube first (tube 1), the outermost last.
# Units are SI: metres and 1/m. Each tube is straight for straight_length_m from its base, then curved
# with the constant pre-curvature curvature_per_m up to its tip (the dominant-stiffness kinematics of
# Iyengar et al. 2020, Eqs. 1-11; ctr_sim.core.kinematics).
#
# Rules the check enforces (it names the field that breaks one):
#   - 1 to 10 tubes (the measured recipes cover 2, 3 and 4; other counts use the nearest one);
#   - length_m > 0, and lengths must not increase from the innermost tube outwards
#     (tube i+1 no longer than tube i), so that every tube's tip can stay behind the one inside it;
#   - curvature_per_m >= 0 (0 = a straight tube);
#   - 0 <= straight_length_m <= length_m;
#   - outer_diameter_m (optional, display only, for the RViz markers): each tube wider than the one inside it.
# The check also warns (and goes on) where learning is known to be harder: tubes less than 5 mm
# apart in length (narrow extension windows), or curvatures outside 2-20 1/m (not tried here).
#
# This example is Table 1 of the paper (3 tubes); experiments/tube_sets/random_*.yaml are ten random ones.
tubes:
  - name: inner            # tube 1, innermost
    length_m: 0.15         # overall length L_1 (m)
    curvature_per_m: 16.0  # pre-curvature kappa_1 (1/m); radius = 1 / kappa = 62.5 mm
    straight_length_m: 0.0 # straight part at the base (m); 0 = curved along its whole length
  - name: middle
    length_m: 0.10
    curvature_per_m: 9.0
    straight_length_m: 0.0
  - name: outer            # the outermost tube
    length_m: 0.07
    curvature_per_m: 4.0
    straight_length_m: 0.0
    # outer_diameter_m: 0.003   # optional, display only
