"""Loading and validating the declarative specs (robot, learning, experiments, sweeps)."""
