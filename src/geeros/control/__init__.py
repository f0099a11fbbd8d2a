"""Control design and controllers: the robot's own PI law, LQR, pole placement, estimators."""
