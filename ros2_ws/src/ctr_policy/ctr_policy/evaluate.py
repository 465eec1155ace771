"""``python -m ctr_policy.evaluate``: the evaluation command (see :mod:`ctr_policy.evaluation`)."""

import sys

from ctr_policy.evaluation import main

if __name__ == "__main__":
    sys.exit(main())
