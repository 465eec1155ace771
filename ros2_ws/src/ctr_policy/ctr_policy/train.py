"""``python -m ctr_policy.train``, kept as documented: runs :mod:`ctr_policy.learning.train`."""

import sys

from ctr_policy.learning.train import main

if __name__ == "__main__":
    sys.exit(main())
