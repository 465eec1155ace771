"""Bring-up of the concentric tube robot: launch files, parameter files, RViz and Foxglove layouts (share/ctr_bringup)."""
