"""``python -m ctr_policy.evaluate``, kept as documented: runs :mod:`ctr_policy.evaluation.evaluate`."""

import sys

from ctr_policy.evaluation.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
