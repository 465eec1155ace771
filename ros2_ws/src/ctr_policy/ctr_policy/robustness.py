"""``python -m ctr_policy.robustness``, kept as documented: runs :mod:`ctr_policy.evaluation.robustness`."""

import sys

from ctr_policy.evaluation.robustness import main

if __name__ == "__main__":
    sys.exit(main())
