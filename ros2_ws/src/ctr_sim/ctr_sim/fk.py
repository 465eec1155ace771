"""``python -m ctr_sim.fk``, the command issue #31 names, kept as documented: runs :mod:`ctr_sim.core.fk`."""

import sys

from ctr_sim.core.fk import main

if __name__ == "__main__":
    sys.exit(main())
