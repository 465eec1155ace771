"""``python -m ctr_policy.learning.search``: the search's command line (:mod:`ctr_policy.learning.search.cli`)."""

import sys

from ctr_policy.learning.search.cli import main

if __name__ == "__main__":
    sys.exit(main())
