"""Pytest configuration shared by the test suite and the package's doctests."""

# `python -m geeros` entry point: importing it runs the CLI.
collect_ignore = ["src/geeros/__main__.py"]
