"""Pytest configuration shared by the test suite and the package's doctests."""

import pytest

# `python -m geeros` entry point: importing it runs the CLI.
collect_ignore = ["src/geeros/__main__.py"]


@pytest.fixture(autouse=True)
def _english_unless_a_test_says_otherwise(monkeypatch: pytest.MonkeyPatch):
    """Tests read English messages whatever the machine's locale; a test that checks the
    French sets it itself. Subprocesses inherit GEEROS_LANG=en."""
    from geeros.i18n import set_language

    monkeypatch.setenv("GEEROS_LANG", "en")
    set_language(None)
    yield
    set_language(None)
