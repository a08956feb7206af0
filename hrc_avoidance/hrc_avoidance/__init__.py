"""CLIKFR and NMPC human-robot collision avoidance controllers."""
