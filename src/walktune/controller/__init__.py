"""The controller (Sections III-IV): gains, leg states, Q_d (eqs. 16-17), eq. (15)."""
