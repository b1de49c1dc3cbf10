"""Contact and impact (Section II-B to II-D): constraint selection, eq. (5), eq. (7)."""
from walktune.contact.constraints import active_rows, parse_active
from walktune.contact.dynamics import constrained_acceleration
from walktune.contact.impact import impact

__all__ = ["active_rows", "parse_active", "constrained_acceleration", "impact"]
