"""The exploration defaults of the learner, one table (the paper's search results for its four
noise types, Eqs. 12-15; units as read in :mod:`ctr_policy.learning.noise`).

:class:`ctr_policy.learning.config.TrainConfig` (its ``sigma_*``, ``ou_*`` and ``param_sigma``
fields) and :class:`ctr_policy.learning.noise.NoiseSettings` both take their defaults from here.
The other learner defaults live in TrainConfig itself and DdpgSettings reads them from it; these
live apart because config.py checks noise types with :mod:`ctr_policy.learning.noise`, which
therefore cannot import config.py (no import cycle, test_architecture.py).
"""

SIGMA_SINGLE = 0.35  # type 1 sigma, normalised action units (paper: sigma = 0.35)
SIGMA_ROTATION_RAD = 0.025  # type 2 and 4 rotation sigma, rad per step (paper: sigma_alpha = 0.025)
SIGMA_EXTENSION_M = 0.00065  # type 2 extension sigma, m per step (paper: sigma_beta = 0.00065)
OU_SIGMA_EXTENSION_M = 0.00021  # type 4 extension sigma, m per step (paper: sigma_beta = 0.00021)
OU_THETA = 0.3  # type 4 mean-reversion rate theta (paper: 0.3)
PARAM_SIGMA = 0.24  # type 3 initial weight std and target action distance, normalised units (paper: 0.24)
