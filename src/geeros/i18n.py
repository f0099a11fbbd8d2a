"""English and French for everything a user reads.

Strings are written in place as pairs, ``tr("Simulation finished", "Simulation terminée")``,
so each module keeps its own text next to its code. The language comes from
:func:`set_language`, else ``$GEEROS_LANG``, else ``$LANG`` (``fr*`` gives French),
else English.

>>> set_language("fr"); tr("tilt", "inclinaison")
'inclinaison'
>>> set_language("en"); tr("tilt", "inclinaison")
'tilt'
"""

from __future__ import annotations

import os

LANGUAGES = ("en", "fr")
_current: str | None = None


def set_language(lang: str | None) -> None:
    """Choose ``"en"`` or ``"fr"``; ``None`` returns to the environment's choice."""
    global _current
    if lang is not None and lang not in LANGUAGES:
        from geeros.errors import GeerosInputError

        raise GeerosInputError(f"unknown language {lang!r}; use 'en' or 'fr'")
    _current = lang


def language() -> str:
    """The current language, ``"en"`` or ``"fr"``."""
    if _current is not None:
        return _current
    env = os.environ.get("GEEROS_LANG") or os.environ.get("LC_ALL") or os.environ.get("LANG") or ""
    return "fr" if env.lower().startswith("fr") else "en"


def tr(en: str, fr: str, lang: str | None = None) -> str:
    """The English or French text, by ``lang`` or the current language."""
    return fr if (lang or language()) == "fr" else en
