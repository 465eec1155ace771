"""``python -m ctr_policy.track_shapes``, kept as documented: runs :mod:`ctr_policy.evaluation.track_shapes`."""

import sys

from ctr_policy.evaluation.track_shapes import main

if __name__ == "__main__":
    sys.exit(main())
