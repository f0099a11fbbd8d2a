"""geeros: digital twin and control-design toolkit of the Geeros self-balancing robot."""

__version__ = "0.1.0"
