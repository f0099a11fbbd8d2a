"""The message catalogue is complete: every string a user reads has its French.

The source is scanned as xgettext would (geeros.i18n.codemod.scan, an AST walk): every
``_t``/``_lt`` msgid has a French entry with the same placeholders, no entry is stale, no
``tr()`` pair or raw user-error message is left, and the cockpit's generated labels are
current. The checks are shown able to fail on small broken trees.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from geeros import i18n
from geeros.i18n import _lt, _t, codemod, set_language, web

CATALOGUE = codemod.load_catalogue()
SCAN = codemod.scan()


def _places(findings: list[codemod.Finding]) -> str:
    return "\n".join(str(f) for f in findings)


def test_the_scan_sees_the_package() -> None:
    # Hundreds of messages (the CLI, reports, errors): a scan that found few would be broken.
    assert len(SCAN.msgids) > 500


def test_every_msgid_has_french() -> None:
    messages = CATALOGUE["messages"]
    missing = [places[0] for msgid, places in SCAN.msgids.items() if not messages.get(msgid)]
    assert not missing, "no French in src/geeros/i18n/catalogue.json for:\n" + _places(missing)


def test_no_stale_entries() -> None:
    stale = sorted(set(CATALOGUE["messages"]) - set(SCAN.msgids))
    assert not stale, (
        f"unused catalogue entries (python -m geeros.i18n.codemod drops them): {stale}"
    )


def test_placeholders_identical_in_both_languages() -> None:
    for msgid, fr in CATALOGUE["messages"].items():
        assert codemod.placeholders(fr) == codemod.placeholders(msgid), msgid
    for key, entry in CATALOGUE["web"].items():
        assert codemod.placeholders(entry["fr"]) == codemod.placeholders(entry["en"]), key


def test_every_french_template_formats() -> None:
    # A French text with a broken brace or a field the English lacks would raise when shown.
    for msgid, fr in CATALOGUE["messages"].items():
        names = codemod.placeholders(msgid)
        if names:
            fields = {n: _AnyValue() for n in names}
            assert isinstance(fr.format(**fields), str), msgid


class _AnyValue:
    """Accepts any format spec and conversion, as a test stand-in for a field's value."""

    def __format__(self, spec: str) -> str:
        return "x"

    def __repr__(self) -> str:
        return "x"

    def __getattr__(self, name: str) -> _AnyValue:
        return self

    def __getitem__(self, key: object) -> _AnyValue:
        return self


def test_no_pair_or_raw_error_left() -> None:
    assert not SCAN.pairs, "tr() left (run python -m geeros.i18n.codemod):\n" + _places(SCAN.pairs)
    assert not SCAN.raw_errors, "user-error messages without _t():\n" + _places(SCAN.raw_errors)
    assert not SCAN.dynamic, "_t() with a msgid that is not a literal:\n" + _places(SCAN.dynamic)
    assert not SCAN.eager_at_import, "_t() at import time (use _lt):\n" + _places(
        SCAN.eager_at_import
    )


def test_cockpit_labels_generated_from_the_catalogue() -> None:
    assert web.main(["--check"]) == 0
    ts = web.TS_MODULE.read_text(encoding="utf-8")
    for key, entry in CATALOGUE["web"].items():
        assert f"'{key}': {{ en: " in ts
        assert web._ts_string(entry["fr"]) in ts


def test_cockpit_check_fails_on_a_stale_module(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    stale = tmp_path / "i18n.generated.ts"
    stale.write_text(web.render_typescript(CATALOGUE["web"]).replace("Tombé", "Tombe"))
    monkeypatch.setattr(web, "TS_MODULE", stale)
    assert web.main(["--check"]) == 1


def test_translation_and_laziness() -> None:
    try:
        set_language("fr")
        assert _t("error") == "erreur"
        label = _lt("error")
        set_language("en")
        assert str(label) == "error"  # looked up when shown, not when made
        set_language("fr")
        assert f"{label}" == "erreur"
        assert _t("error", "en") == "error"
    finally:
        set_language(None)


def test_french_error_end_to_end() -> None:
    # The example: a fully French message for an out-of-range control period.
    out = subprocess.run(
        [sys.executable, "-m", "geeros", "--lang", "fr", "design", "lqr", "--dt", "0.5"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("geeros: erreur: dt = 0.5"), line
    assert "must" not in line and "allowed" not in line and "doit" in line, line


# -- the checks and the codemod on small trees -------------------------------------------

_ERRORS = """
class GeerosInputError(ValueError):
    pass


class BadThing(GeerosInputError):
    pass
"""

_MODULE = '''
"""A module written before the catalogue."""

from __future__ import annotations

from geeros.i18n import tr

from .errors import BadThing


def describe(n: int, speed: float, lang: str | None = None) -> str:
    if n < 0:
        raise BadThing(f"n = {n!r} must be >= 0 (speed {speed:.2f} m/s)")
    if n > 9:
        raise BadThing("too many robots")
    return tr(
        f"{n} robots at {speed:.{n}f} m/s, {{braces}}",
        f"{n} robots à {speed:.{n}f} m/s, {{accolades}}",
        lang,
    )


def title() -> str:
    return tr("Report", "Rapport")
'''


def _tree(tmp_path: Path) -> tuple[Path, Path]:
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "errors.py").write_text(textwrap.dedent(_ERRORS))
    (root / "mod.py").write_text(_MODULE)
    cat = tmp_path / "catalogue.json"
    known = {"too many robots": "trop de robots", "old text": "ancien texte"}
    cat.write_text(json.dumps({"messages": known, "web": {}}))
    return root, cat


def test_codemod_converts_and_is_idempotent(tmp_path: Path) -> None:
    root, cat = _tree(tmp_path)
    report = codemod.run(root, cat)
    assert (report.converted, report.wrapped) == (2, 2)
    assert [f.what for f in report.no_french] == ["n = {n!r} must be >= 0 (speed {speed:.2f} m/s)"]
    assert report.stale == ["old text"]
    converted = (root / "mod.py").read_text()
    assert "tr(" not in converted and "from geeros.i18n import _t\n" in converted
    messages = json.loads(cat.read_text())["messages"]
    assert messages == {
        "{n} robots at {speed:.{n}f} m/s, {{braces}}": (
            "{n} robots à {speed:.{n}f} m/s, {{accolades}}"
        ),
        "Report": "Rapport",
        "too many robots": "trop de robots",
    }
    # The converted module runs and gives the same text the pair gave.
    namespace: dict[str, object] = {}
    code = converted.replace("from .errors import BadThing", "BadThing = ValueError")
    exec(compile(code, "mod.py", "exec"), namespace)
    describe = namespace["describe"]
    assert describe(2, 1.5, "en") == "2 robots at 1.50 m/s, {braces}"  # type: ignore[operator]
    # Idempotent: a second run changes no file and the same catalogue.
    before = {p: p.read_text() for p in [*root.iterdir(), cat]}
    again = codemod.run(root, cat)
    assert again.changed == [] and again.converted == again.wrapped == 0
    assert {p: p.read_text() for p in before} == before


def test_codemod_takes_french_from_another_catalogue(tmp_path: Path) -> None:
    # The lead's replay: another branch's catalogue supplies the French of a wrapped error.
    root, cat = _tree(tmp_path)
    other = tmp_path / "other.json"
    msgid = "n = {n!r} must be >= 0 (speed {speed:.2f} m/s)"
    other.write_text(json.dumps({"messages": {msgid: "n = {n!r} doit être >= 0"}, "web": {}}))
    report = codemod.run(root, cat, merge=[other])
    assert report.no_french == []
    assert json.loads(cat.read_text())["messages"][msgid] == "n = {n!r} doit être >= 0"


def test_scan_flags_what_the_test_refuses(tmp_path: Path) -> None:
    root, _ = _tree(tmp_path)
    found = codemod.scan(root)
    assert len(found.pairs) == 2 and len(found.raw_errors) == 2
    (root / "late.py").write_text('from geeros.i18n import _t\n\nTITLE = _t("x")\n')
    assert [f.what for f in codemod.scan(root).eager_at_import] == ["x"]


def test_catalogue_is_read_lazily() -> None:
    # import geeros.i18n must not read the file (import time, issue 14 item 6): the cache
    # is filled by the first French lookup only.
    code = "import geeros.i18n as i; print(i.catalogue.cache_info().currsize)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0"


@pytest.mark.parametrize("lang", ["en", "fr"])
def test_tr_shim_still_works(lang: str) -> None:
    assert i18n.tr("yes", "oui", lang) == {"en": "yes", "fr": "oui"}[lang]
