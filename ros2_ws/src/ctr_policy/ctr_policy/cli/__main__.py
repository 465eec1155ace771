"""``python -m ctr_policy.cli``: the ``ctr`` command."""

import sys

from ctr_policy.cli.ctr import main

sys.exit(main())
