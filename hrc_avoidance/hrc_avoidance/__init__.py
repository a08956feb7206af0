"""CLIKFR and NMPC human-robot collision avoidance controllers and the avoidance node."""
