"""Moved to `walktune.testing.fake` (a testing hook, not part of tuning); kept as an alias for old imports."""
from walktune.testing.fake import fake_margin, fake_rollout, slowed_fake_rollout

__all__ = ["fake_margin", "fake_rollout", "slowed_fake_rollout"]
