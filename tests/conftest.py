"""Cross-package tests run against the built workspace (``source scripts/env.sh`` first; make test does).

None of them joins a DDS graph; discovery is kept on this machine all the same.
"""

import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
