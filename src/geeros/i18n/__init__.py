"""English and French for everything a user reads, through one message catalogue.

Every user-facing string is an English message id passed to :func:`_t`, gettext-style;
its French lives in the catalogue file ``geeros/i18n/catalogue.json`` (key ``"messages"``:
English msgid to French). Values go in as named ``str.format`` placeholders, so the
template is the same in both languages: ``_t("dt = {dt:g} s", dt=dt)``. The cockpit's
labels are in the same file (key ``"web"``) and are generated into
``web/src/i18n.generated.ts`` by ``python -m geeros.i18n``.

The language comes from :func:`set_language`, else ``$GEEROS_LANG``, else ``$LC_ALL`` /
``$LANG`` (``fr*`` gives French), else English. :func:`_t` translates when it is called;
:func:`_lt` gives a lazy text for module-level tables, translated each time it is shown.
``docs/i18n.md`` explains how to add a string; ``python -m geeros.i18n.codemod`` turns the
older in-place pairs ``tr("english", "français")`` into catalogue calls.

>>> set_language("fr"); _t("error")
'erreur'
>>> set_language("en"); _t("error")
'error'
>>> _t("{path} = {value} must be a string", "fr", path="name", value=3)
'name = 3 doit être une chaîne'
"""

from __future__ import annotations

import os
from functools import cache
from typing import Any

LANGUAGES = ("en", "fr")
#: The catalogue file, inside the package.
CATALOGUE_FILE = "catalogue.json"
_current: str | None = None
_from_environment: str | None = None


def set_language(lang: str | None) -> None:
    """Choose ``"en"`` or ``"fr"``; ``None`` returns to the environment's choice.

    Parameters
    ----------
    lang : {"en", "fr"} or None
        The language of every message from now on.

    Raises
    ------
    GeerosInputError
        For any other language.
    """
    global _current, _from_environment
    if lang is not None and lang not in LANGUAGES:
        from geeros.errors import GeerosInputError

        raise GeerosInputError(_t("unknown language {lang!r}; use 'en' or 'fr'", lang=lang))
    _current = lang
    _from_environment = None  # read again at the next message


def language() -> str:
    """The current language, ``"en"`` or ``"fr"``.

    The environment is read at the first message after :func:`set_language` (a few
    microseconds each time would show on the twin's message path).
    """
    global _from_environment
    if _current is not None:
        return _current
    if _from_environment is None:
        env = os.environ.get("GEEROS_LANG") or os.environ.get("LC_ALL") or os.environ.get("LANG")
        _from_environment = "fr" if (env or "").lower().startswith("fr") else "en"
    return _from_environment


@cache
def catalogue() -> dict[str, Any]:
    """The catalogue file's content: ``{"messages": {en: fr}, "web": {id: {en, fr}}}``.

    Read once, on the first French lookup (``import geeros`` stays fast).
    """
    import json
    from importlib import resources

    text = resources.files(__name__).joinpath(CATALOGUE_FILE).read_text(encoding="utf-8")
    data: dict[str, Any] = json.loads(text)
    return data


def _t(msgid: str, lang: str | None = None, /, **fields: Any) -> str:
    """The message ``msgid`` (its English text) in ``lang`` or the current language.

    Parameters
    ----------
    msgid : str
        The English text, the catalogue's key; a ``str.format`` template when ``fields``
        are given (braces doubled), plain text otherwise.
    lang : str, optional
        ``"en"`` or ``"fr"``; the current language when omitted.
    **fields
        The template's named placeholders.

    Returns
    -------
    str
        The French text when French is chosen and the catalogue has it, else the English,
        with the placeholders filled.
    """
    text = msgid
    if (lang or language()) == "fr":
        text = catalogue()["messages"].get(msgid, msgid)
    return text.format(**fields) if fields else text


#: Separates a context from its msgid in a catalogue key (gettext's ``msgctxt``).
CONTEXT_SEP = "\x04"


def _pt(context: str, msgid: str, lang: str | None = None, /, **fields: Any) -> str:
    """:func:`_t` for a msgid whose French depends on where it is used (gettext's pgettext).

    The catalogue key is ``context + CONTEXT_SEP + msgid``; English shows ``msgid``.

    Parameters
    ----------
    context : str
        What tells the uses apart, e.g. ``"count of robots"``.
    msgid : str
        The English text, as for :func:`_t`.
    lang : str, optional
        ``"en"`` or ``"fr"``; the current language when omitted.
    **fields
        The template's named placeholders.

    Returns
    -------
    str
        The text in the chosen language, with the placeholders filled.
    """
    text = msgid
    if (lang or language()) == "fr":
        text = catalogue()["messages"].get(context + CONTEXT_SEP + msgid, msgid)
    return text.format(**fields) if fields else text


class LazyText:
    """A message translated each time it is shown (``str()``, ``format``, ``%``).

    For module-level tables and defaults built before ``--lang`` is known; made by
    :func:`_lt`.

    Parameters
    ----------
    msgid : str
        The English text, the catalogue's key.
    fields : dict
        The template's named placeholders (empty for plain text).
    """

    __slots__ = ("fields", "msgid")

    def __init__(self, msgid: str, fields: dict[str, Any]) -> None:
        self.msgid = msgid
        self.fields = fields

    def __str__(self) -> str:
        return _t(self.msgid, **self.fields)

    def text(self, lang: str | None = None) -> str:
        """The message in ``lang``, else the current language.

        Parameters
        ----------
        lang : {"en", "fr"}, optional
            The language; the current one when omitted.
        """
        return _t(self.msgid, lang, **self.fields)

    def __repr__(self) -> str:
        return f"_lt({self.msgid!r})"

    def __format__(self, spec: str) -> str:
        return format(str(self), spec)

    def __mod__(self, values: Any) -> str:
        return str(self) % values

    def __add__(self, other: str) -> str:
        return str(self) + other

    def __radd__(self, other: str) -> str:
        return other + str(self)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, LazyText):
            return (self.msgid, self.fields) == (other.msgid, other.fields)
        return str(self) == other

    def __hash__(self) -> int:
        return hash(self.msgid)


def _lt(msgid: str, /, **fields: Any) -> LazyText:
    """A lazy :func:`_t`: the message is looked up when shown, in the language of that time."""
    return LazyText(msgid, fields)


def tr(en: str, fr: str, lang: str | None = None) -> str:
    """Deprecated in-place pair: the English or French text, by ``lang`` or the current language.

    Parameters
    ----------
    en, fr : str
        The text in English and in French.
    lang : {"en", "fr"}, optional
        The language; the current one when omitted.

    Kept so that code written before the catalogue still runs;
    ``python -m geeros.i18n.codemod`` converts each call to :func:`_t` and moves the French
    into the catalogue (``tests/test_i18n_catalogue.py`` refuses a ``tr()`` left in the source).
    """
    return fr if (lang or language()) == "fr" else en
