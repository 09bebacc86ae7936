"""Algorithm 1, its update rules and the force probe interface."""
