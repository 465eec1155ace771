"""The one exception of :mod:`ctr_policy.bags`."""


class BagError(ValueError):
    """A bag that cannot be written or read; the message names the file and the problem."""
