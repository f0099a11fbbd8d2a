"""Closed-loop simulation: plant, actuators, sensors, estimator, controller; single and batch."""
