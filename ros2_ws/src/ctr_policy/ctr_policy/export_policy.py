"""``python -m ctr_policy.export_policy``, kept as documented: runs :mod:`ctr_policy.learning.export_policy`."""

import sys

from ctr_policy.learning.export_policy import main

if __name__ == "__main__":
    sys.exit(main())
