"""``python -m ctr_policy.ladder``: runs :mod:`ctr_policy.evaluation.ladder` (the sim-to-real ladder)."""

import sys

from ctr_policy.evaluation.ladder import main

if __name__ == "__main__":
    sys.exit(main())
