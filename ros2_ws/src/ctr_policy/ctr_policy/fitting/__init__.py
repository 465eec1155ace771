"""``python -m ctr_policy.fit``: one command from a tube file to a running controller (:mod:`.pipeline`)."""
