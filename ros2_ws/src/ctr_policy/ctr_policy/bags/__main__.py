"""``python -m ctr_policy.bags info|echo PATH``: summarise bags and print their messages (see :mod:`ctr_policy.bags.cli`)."""

import sys

from ctr_policy.bags.cli import main

sys.exit(main())
