"""``python -m ctr_policy.search``, kept as documented: runs :mod:`ctr_policy.learning.search`."""

import sys

from ctr_policy.learning.search import main

if __name__ == "__main__":
    sys.exit(main())
