"""Contact and impact (Section II-B to II-D): constraint selection, eq. (5) (and with
the friction cone: sliding impacts), eq. (7)."""
from walktune.contact.constraints import active_rows, parse_active
from walktune.contact.dynamics import constrained_acceleration
from walktune.contact.impact import impact
from walktune.contact.impact_friction import FrictionImpact, friction_impact

__all__ = ["FrictionImpact", "active_rows", "constrained_acceleration", "friction_impact", "impact", "parse_active"]
