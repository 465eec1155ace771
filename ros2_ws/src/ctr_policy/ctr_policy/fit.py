"""``python -m ctr_policy.fit``: runs :mod:`ctr_policy.fitting.pipeline` (tube file -> policy, report, run command)."""

import sys

from ctr_policy.fitting.pipeline import main

if __name__ == "__main__":
    sys.exit(main())
