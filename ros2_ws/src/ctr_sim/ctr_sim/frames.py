"""TF frame names of the robot (the one home of them): the base and the tip."""

BASE_FRAME = "ctr_base"  # z along the insertion axis, origin at the tube exit
TIP_FRAME = "ctr_tip"  # the innermost tube's tip
