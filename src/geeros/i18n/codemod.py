"""Move the source's user-facing text into the message catalogue (re-runnable, idempotent).

``python -m geeros.i18n.codemod [ROOT]`` (ROOT defaults to the ``geeros`` package):

- every ``tr(EN, FR[, lang])`` whose two texts are string literals or f-strings becomes
  ``_t(MSGID[, lang], name=expr, ...)``: an f-string becomes a ``str.format`` template with
  named placeholders (conversions and format specs kept), and ``FR`` goes into the
  catalogue under ``MSGID``; at module level (outside any function) it becomes the lazy
  ``_lt(...)``;
- the literal or f-string message of ``raise E(...)``, where ``E`` is
  :class:`geeros.errors.GeerosInputError` or one of its subclasses (found in the source by
  their ``class`` statements), and of ``fail(path, message)`` (:func:`geeros.validation.fail`)
  is wrapped into ``_t(...)``; its French is taken from the catalogue when the msgid is
  already there;
- the ``geeros.i18n`` imports are updated, entries no call uses any more are dropped from the
  catalogue, and ``ruff check --fix-only`` and ``ruff format`` are run on the changed files.

It prints what it could not convert and which msgids have no French; running it twice
changes nothing. :func:`scan` is the same analysis, used by ``tests/test_i18n_catalogue.py``.
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import shutil
import string
import subprocess
import sys
import tokenize
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

PACKAGE_DIR = Path(__file__).resolve().parents[1]
CATALOGUE_PATH = Path(__file__).resolve().with_name("catalogue.json")
#: The catalogue functions (eager, lazy) and the deprecated pair.
CALLS = ("_t", "_lt")
PAIR = "tr"
#: The call with a context (gettext's pgettext): ``_pt(context, msgid, ...)``.
CONTEXT_CALL = "_pt"
CONTEXT_SEP = "\x04"
ROOT_ERROR = "GeerosInputError"
#: ruff's line length: a long msgid is split into implicitly concatenated literals.
LINE = 100


@dataclass
class Finding:
    """One place in the source: ``path:line`` and what was found there."""

    path: str
    line: int
    what: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.what}"


@dataclass
class Scan:
    """What :func:`scan` finds in the source tree."""

    #: msgid -> places it is used (in ``_t``/``_lt`` calls).
    msgids: dict[str, list[Finding]] = field(default_factory=dict)
    #: ``_t``/``_lt`` calls whose msgid is not a plain string literal.
    dynamic: list[Finding] = field(default_factory=list)
    #: ``tr()`` calls left in the source.
    pairs: list[Finding] = field(default_factory=list)
    #: Literal or f-string user-error messages not through the catalogue.
    raw_errors: list[Finding] = field(default_factory=list)
    #: ``_t`` calls at module level (translated at import, before ``--lang`` is known).
    eager_at_import: list[Finding] = field(default_factory=list)


def source_files(root: Path) -> list[Path]:
    """The Python files under ``root``, without the i18n tools (this codemod, the TS generator)."""
    here = Path(__file__).resolve().parent
    tools = {here / "codemod.py", here / "web.py", here / "__main__.py"}
    return sorted(p for p in root.rglob("*.py") if p.resolve() not in tools)


def user_error_classes(trees: list[ast.Module]) -> set[str]:
    """Names of ``GeerosInputError`` and of every class deriving from it in ``trees``."""
    bases: dict[str, set[str]] = {}
    for tree in trees:
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                bases.setdefault(node.name, set()).update(_name(b) for b in node.bases)
    found = {ROOT_ERROR}
    grew = True
    while grew:
        grew = False
        for name, parents in bases.items():
            if name not in found and parents & found:
                found.add(name)
                grew = True
    return found


def _name(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return ""


def _is_text(node: ast.AST) -> bool:
    return (isinstance(node, ast.Constant) and isinstance(node.value, str)) or isinstance(
        node, ast.JoinedStr
    )


def _function_nodes(tree: ast.Module) -> set[int]:
    inside: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            inside.update(id(n) for n in ast.walk(node) if n is not node)
    return inside


def _message_sinks(tree: ast.Module, errors: set[str]) -> list[tuple[ast.Call, int]]:
    """``(call, index of the message argument)`` of user errors raised and ``fail()`` calls."""
    sinks: list[tuple[ast.Call, int]] = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Raise)
            and isinstance(node.exc, ast.Call)
            and _name(node.exc.func) in errors
            and node.exc.args
        ):
            sinks.append((node.exc, 0))
        elif isinstance(node, ast.Call) and _name(node.func) == "fail" and len(node.args) >= 2:
            sinks.append((node, 1))
    return sinks


def scan(root: Path = PACKAGE_DIR) -> Scan:
    """Find the catalogue calls, the ``tr()`` pairs and the raw user-error messages.

    Parameters
    ----------
    root : Path
        The package directory to scan (default: geeros').

    Returns
    -------
    Scan
        What was found, each with its ``path:line``.
    """
    files = source_files(root)
    trees = {p: ast.parse(p.read_text(encoding="utf-8"), str(p)) for p in files}
    errors = user_error_classes(list(trees.values()))
    out = Scan()
    for path, tree in trees.items():
        rel = str(path.relative_to(root.parent))
        inside = _function_nodes(tree)
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            name = node.func.id if isinstance(node.func, ast.Name) else ""
            if name in CALLS or name == CONTEXT_CALL:
                ids = node.args[:2] if name == CONTEXT_CALL else node.args[:1]
                if ids and all(
                    isinstance(a, ast.Constant) and isinstance(a.value, str) for a in ids
                ):
                    key = CONTEXT_SEP.join(a.value for a in ids)  # type: ignore[attr-defined]
                    where = Finding(rel, node.lineno, key)
                    out.msgids.setdefault(key, []).append(where)
                    if name == "_t" and id(node) not in inside:
                        out.eager_at_import.append(where)
                elif path.resolve() != Path(__file__).resolve().with_name("__init__.py"):
                    # (the lazy text's own lookup is the one call with a variable msgid)
                    out.dynamic.append(Finding(rel, node.lineno, ast.unparse(node)[:80]))
            elif name == PAIR:
                out.pairs.append(Finding(rel, node.lineno, ast.unparse(node)[:80]))
        for call, k in _message_sinks(tree, errors):
            if _is_text(call.args[k]):
                out.raw_errors.append(Finding(rel, call.lineno, ast.unparse(call.args[k])[:80]))
    return out


def placeholders(template: str) -> list[str]:
    """The named fields of a ``str.format`` template, sorted, each once, with those of the
    format specs (``[]`` if it is not a template); a translation may repeat a field.
    A catalogue key's context (before ``CONTEXT_SEP``) is left out."""
    template = template.rsplit(CONTEXT_SEP, 1)[-1]
    names: set[str] = set()
    try:
        for _, name, spec, _ in string.Formatter().parse(template):
            if name is not None:
                names.add(re.split(r"[.\[]", name)[0])
                names.update(placeholders(spec or ""))
    except ValueError:
        return []
    return sorted(names)


# -- conversion ---------------------------------------------------------------------------


class _Names:
    """Placeholder names for f-string expressions, shared by the English and French texts."""

    def __init__(self) -> None:
        self.by_source: dict[str, str] = {}
        self.fields: dict[str, str] = {}

    def name(self, expr: ast.expr) -> str:
        source = ast.unparse(expr)
        if source in self.by_source:
            return self.by_source[source]
        base = _base_name(expr) or "value"
        base = "lang_" if base == "lang" else base
        name, k = base, 1
        while name in self.fields:
            k += 1
            name = f"{base}{k}"
        self.by_source[source] = name
        self.fields[name] = source
        return name


def _base_name(expr: ast.expr) -> str:
    """A readable field name for an f-string expression: ``known`` for
    ``", ".join(sorted(known))``, ``n_items`` for ``len(items)``, ``value_type`` for
    ``type(value).__name__``; ``""`` when nothing fits."""
    if isinstance(expr, ast.Name):
        return expr.id
    if isinstance(expr, ast.Attribute):
        return _base_name(expr.value) if expr.attr.startswith("__") else expr.attr
    if isinstance(expr, ast.Subscript):
        return _base_name(expr.value)
    if isinstance(expr, ast.Call):
        func = _name(expr.func)
        inner = _base_name(expr.args[0]) if expr.args else ""
        if func == "len" and inner:
            return f"n_{inner}"
        if func == "type" and inner:
            return f"{inner}_type"
        if inner:
            return inner
        if isinstance(expr.func, ast.Attribute):
            return _base_name(expr.func.value)
    return ""


def _template(node: ast.expr, names: _Names) -> str:
    """The ``str.format`` template of a literal or f-string (literal braces doubled)."""
    if isinstance(node, ast.Constant):
        return str(node.value).replace("{", "{{").replace("}", "}}")
    assert isinstance(node, ast.JoinedStr)
    parts: list[str] = []
    for value in node.values:
        if isinstance(value, ast.Constant):
            parts.append(str(value.value).replace("{", "{{").replace("}", "}}"))
        else:
            assert isinstance(value, ast.FormattedValue)
            text = "{" + names.name(value.value)
            if value.conversion != -1:
                text += "!" + chr(value.conversion)
            if value.format_spec is not None:
                text += ":" + _template(value.format_spec, names).replace("{{", "{").replace(
                    "}}", "}"
                )
            parts.append(text + "}")
    return "".join(parts)


def _has_fields(node: ast.expr) -> bool:
    return isinstance(node, ast.JoinedStr) and any(
        isinstance(v, ast.FormattedValue) for v in node.values
    )


def _plain(node: ast.expr) -> str:
    if isinstance(node, ast.Constant):
        return str(node.value)
    assert isinstance(node, ast.JoinedStr)
    return "".join(str(v.value) for v in node.values if isinstance(v, ast.Constant))


def _texts(nodes: list[ast.expr]) -> tuple[list[str], dict[str, str]]:
    """The msgid-style texts of ``nodes`` and the fields they share (``name -> source``)."""
    if not any(_has_fields(n) for n in nodes):
        return [_plain(n) for n in nodes], {}
    names = _Names()
    return [_template(n, names) for n in nodes], names.fields


def _chunks(text: str, width: int) -> list[str]:
    """``text`` cut after spaces into pieces of at most about ``width`` characters."""
    chunks, current = [], ""
    for word in re.split(r"(?<= )", text):
        if current and len(current) + len(word) > width:
            chunks.append(current)
            current = ""
        current += word
    return [*chunks, current]


def _quoted(text: str) -> str:
    """``text`` as a Python literal, in double quotes unless it holds one (ruff's style)."""
    r = repr(text)
    return '"' + r[1:-1] + '"' if r[0] == "'" and '"' not in text else r


def _call(
    func: str,
    msgid: str,
    lang: str | None,
    fields: dict[str, str],
    quote: str | None = None,
    indent: int = 0,
    col: int = 0,
    tail: int = 0,
) -> str | None:
    """The catalogue call's source, as ruff would lay it out from column ``col`` of a line
    indented by ``indent``, followed by ``tail`` characters on its last line; a long msgid
    is split into implicitly concatenated literals.
    Inside an f-string quoted with ``quote``: one line without that quote, a backslash or a
    newline (Python 3.11's rule), else ``None``."""
    rest = ([lang] if lang else []) + [f"{k}={v}" for k, v in fields.items()]
    if quote is not None:
        first = ('"' + msgid + '"') if quote == "'" else repr(msgid)
        text = f"{func}(" + ", ".join([first, *rest]) + ")"
        bad = quote in text or "\\" in text or "\n" in text or first.startswith(quote)
        return None if bad else text
    single = f"{func}(" + ", ".join([_quoted(msgid), *rest]) + ")"
    if col + len(single) + tail <= LINE:
        return single
    pad = " " * (indent + 4)
    pieces = [_quoted(c) for c in _chunks(msgid, LINE - len(pad) - 4)]
    lines = [pad + c for c in pieces]
    lines[-1] += ","
    lines += [pad + a + "," for a in rest]
    lines[-1] = lines[-1][:-1]
    return f"{func}(\n" + "\n".join(lines) + "\n" + " " * indent + ")"


def _fstring_quotes(source: str) -> list[tuple[tuple[int, int], tuple[int, int], str]]:
    """``(start, end, quote)`` of every f-string token, in byte columns like the AST's."""
    lines = source.splitlines(keepends=True)

    def byte_col(row: int, col: int) -> int:
        return len(lines[row - 1][:col].encode("utf-8")) if row - 1 < len(lines) else col

    spans = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.STRING:
            prefix = re.match(r"[a-zA-Z]*", tok.string).group(0)  # type: ignore[union-attr]
            if "f" in prefix.lower():
                quote = tok.string[len(prefix)]
                (r0, c0), (r1, c1) = tok.start, tok.end
                spans.append(((r0, byte_col(r0, c0)), (r1, byte_col(r1, c1)), quote))
    return spans


@dataclass
class _Edit:
    start: tuple[int, int]
    end: tuple[int, int]
    text: str


@dataclass
class Report:
    """What a codemod run did and could not do."""

    changed: list[str] = field(default_factory=list)
    converted: int = 0
    wrapped: int = 0
    not_converted: list[Finding] = field(default_factory=list)
    no_french: list[Finding] = field(default_factory=list)
    conflicts: list[Finding] = field(default_factory=list)
    placeholder_mismatch: list[Finding] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)


def _pos(node: ast.AST) -> tuple[tuple[int, int], tuple[int, int]]:
    start = (node.lineno, node.col_offset)  # type: ignore[attr-defined]
    end = (node.end_lineno, node.end_col_offset)  # type: ignore[attr-defined]
    return start, end


def _apply(source: str, edits: list[_Edit]) -> str:
    """Replace the (byte-column) spans of ``edits``, outermost first, nested ones skipped."""
    lines = source.encode("utf-8").splitlines(keepends=True)
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    data = source.encode("utf-8")

    def at(p: tuple[int, int]) -> int:
        return offsets[p[0] - 1] + p[1]

    spans = sorted(((at(e.start), at(e.end), e.text) for e in edits), key=lambda s: s[0])
    kept: list[tuple[int, int, str]] = []
    for s in spans:
        if kept and s[0] < kept[-1][1]:
            continue
        kept.append(s)
    for a, b, text in reversed(kept):
        data = data[:a] + text.encode("utf-8") + data[b:]
    return data.decode("utf-8")


def _convert_source(
    source: str, rel: str, errors: set[str], messages: dict[str, str], report: Report, phase: str
) -> tuple[str, set[str]]:
    """One pass over a module: the ``tr()`` pairs (``phase="pairs"``) or the user-error
    messages (``"sinks"``); nested calls are left to the next pass."""
    tree = ast.parse(source)
    inside = _function_nodes(tree)
    fstrings = _fstring_quotes(source)
    lines = source.splitlines()

    def layout(node: ast.AST) -> dict[str, Any]:
        start, end = _pos(node)
        line, last = lines[start[0] - 1], lines[end[0] - 1]
        quote = next((q for a, b, q in fstrings if a < start < b), None)
        col = len(line.encode("utf-8")[: start[1]].decode("utf-8", "ignore"))
        tail = len(last.encode("utf-8")[end[1] :].decode("utf-8", "ignore"))
        indent = len(line) - len(line.lstrip())
        return {"quote": quote, "indent": indent, "col": col, "tail": tail}

    edits: list[_Edit] = []
    used: set[str] = set()
    for node in ast.walk(tree) if phase == "pairs" else ():
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)):
            continue
        if node.func.id != PAIR:
            continue
        lang_nodes = node.args[2:3] + [k.value for k in node.keywords if k.arg == "lang"]
        if len(node.args) < 2 or not all(_is_text(a) for a in node.args[:2]):
            report.not_converted.append(Finding(rel, node.lineno, ast.unparse(node)[:100]))
            continue
        (en, fr), fields = _texts(node.args[:2])
        func = "_t" if id(node) in inside else "_lt"
        lang = ast.unparse(lang_nodes[0]) if lang_nodes else None
        start, end = _pos(node)
        text = _call(func, en, lang, fields, **layout(node))
        if text is None:
            report.not_converted.append(Finding(rel, node.lineno, ast.unparse(node)[:100]))
            continue
        if placeholders(en) != placeholders(fr):
            report.placeholder_mismatch.append(Finding(rel, node.lineno, en))
        if messages.get(en, fr) != fr:
            report.conflicts.append(Finding(rel, node.lineno, f"{en!r}: {messages[en]!r} / {fr!r}"))
        else:
            messages[en] = fr
        edits.append(_Edit(start, end, text))
        used.add(func)
        report.converted += 1
    for call, k in _message_sinks(tree, errors) if phase == "sinks" else ():
        arg = call.args[k]
        if not _is_text(arg):
            continue
        (en,), fields = _texts([arg])
        start, end = _pos(arg)
        text = _call("_t", en, None, fields, **layout(arg))
        if text is None:
            report.not_converted.append(Finding(rel, call.lineno, ast.unparse(arg)[:100]))
            continue
        if en not in messages:
            report.no_french.append(Finding(rel, call.lineno, en))
        edits.append(_Edit(start, end, text))
        used.add("_t")
        report.wrapped += 1
    return (_apply(source, edits) if edits else source), used


def _convert_file(path: Path, errors: set[str], messages: dict[str, str], report: Report) -> str:
    """The module at ``path`` converted: pairs (twice, for nested ones), then messages."""
    source = path.read_text(encoding="utf-8")
    rel = str(path.relative_to(PACKAGE_DIR.parent)) if PACKAGE_DIR in path.parents else str(path)
    new, used = source, set()
    for k, phase in enumerate(("pairs", "pairs", "sinks")):
        before = len(report.not_converted)
        new, u = _convert_source(new, rel, errors, messages, report, phase)
        used |= u
        if k == 1:
            del report.not_converted[before:]  # reported by the first pass already
    if new == source:
        return source
    tree = ast.parse(new)
    pairs_left = any(
        isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == PAIR
        for n in ast.walk(tree)
    )
    return _fix_imports(new, used, pairs_left)


def _fix_imports(source: str, used: set[str], pairs_left: bool) -> str:
    """``from geeros.i18n import ...`` lines naming what the module now uses."""
    tree = ast.parse(source)
    edits: list[_Edit] = []
    top_level = False
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "geeros.i18n":
            names = [a.name for a in node.names]
            is_top = node in tree.body
            top_level = top_level or is_top
            keep = [n for n in names if n != PAIR or pairs_left]
            add = sorted(used - set(keep)) if (is_top or PAIR in names) else []
            new = sorted(set(keep + add), key=lambda n: (n.lstrip("_").lower(), n))
            if new != names:
                start, end = _pos(node)
                edits.append(_Edit(start, end, f"from geeros.i18n import {', '.join(new)}"))
    if not top_level and used:
        after = 0
        for stmt in tree.body:
            if isinstance(stmt, ast.Import | ast.ImportFrom) or (
                stmt is tree.body[0] and isinstance(stmt, ast.Expr)
            ):
                after = stmt.end_lineno or 0
            else:
                break
        lines = source.splitlines(keepends=True)
        lines.insert(after, f"from geeros.i18n import {', '.join(sorted(used))}\n")
        source = "".join(lines)
        return _fix_imports(source, used, pairs_left) if edits else source
    return _apply(source, edits) if edits else source


def load_catalogue(path: Path = CATALOGUE_PATH) -> dict[str, dict]:
    """The catalogue file (``{"messages": {}, "web": {}}`` when it does not exist yet)."""
    if not path.exists():
        return {"messages": {}, "web": {}}
    data: dict[str, dict] = json.loads(path.read_text(encoding="utf-8"))
    return data


def dump_catalogue(data: dict[str, dict]) -> str:
    """The catalogue file's text: sorted, one entry per line (diffs and merges stay small)."""
    return json.dumps(data, ensure_ascii=False, indent=1, sort_keys=True) + "\n"


def _ruff(paths: list[Path]) -> None:
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not paths or not Path(ruff).exists():
        return
    files = [str(p) for p in paths]
    subprocess.run([ruff, "check", "--fix-only", "-q", *files], check=False)
    subprocess.run([ruff, "format", "-q", *files], check=False)


def run(
    root: Path = PACKAGE_DIR,
    catalogue: Path = CATALOGUE_PATH,
    prune: bool = True,
    merge: Sequence[Path] = (),
) -> Report:
    """Convert the tree under ``root`` and update ``catalogue``; see the module docstring.

    Parameters
    ----------
    root : Path
        The package directory to convert (default: geeros').
    catalogue : Path
        The catalogue file to update (default: ``geeros/i18n/catalogue.json``).
    prune : bool
        Drop the entries no call uses any more.
    merge : sequence of Path
        Other catalogue files (e.g. another branch's) whose entries are added where
        ``catalogue`` has none, before the conversion (so their French is found) and the
        pruning.

    Returns
    -------
    Report
        What was converted and what is left to do by hand.
    """
    report = Report()
    data = load_catalogue(catalogue)
    messages: dict[str, str] = data.setdefault("messages", {})
    for other in merge:
        extra = load_catalogue(other)
        for msgid, fr in extra.get("messages", {}).items():
            messages.setdefault(msgid, fr)
        for key, entry in extra.get("web", {}).items():
            data.setdefault("web", {}).setdefault(key, entry)
    files = source_files(root)
    trees = {p: ast.parse(p.read_text(encoding="utf-8"), str(p)) for p in files}
    errors = user_error_classes(list(trees.values()))
    changed: list[Path] = []
    for path in trees:
        new = _convert_file(path, errors, messages, report)
        if new != path.read_text(encoding="utf-8"):
            path.write_text(new, encoding="utf-8")
            changed.append(path)
    _ruff(changed)
    report.changed = [str(p) for p in changed]
    used = scan(root).msgids
    report.stale = sorted(set(messages) - set(used))
    if prune:
        for msgid in report.stale:
            del messages[msgid]
    missing = {f.what for f in report.no_french}
    for msgid, places in sorted(used.items()):
        if msgid not in messages and msgid not in missing:
            report.no_french.append(places[0])
    text = dump_catalogue(data)
    if not catalogue.exists() or catalogue.read_text(encoding="utf-8") != text:
        catalogue.write_text(text, encoding="utf-8")
    return report


def main(argv: list[str] | None = None) -> int:
    """Command line: run the codemod and print what is left to do by hand."""
    parser = argparse.ArgumentParser(prog="python -m geeros.i18n.codemod", description=__doc__)
    parser.add_argument("root", nargs="?", type=Path, default=PACKAGE_DIR)
    parser.add_argument("--catalogue", type=Path, default=CATALOGUE_PATH)
    parser.add_argument("--keep-stale", action="store_true", help="keep unused catalogue entries")
    parser.add_argument(
        "--merge",
        type=Path,
        action="append",
        default=[],
        metavar="CATALOGUE",
        help="add the entries of another catalogue file where this one has none (repeatable)",
    )
    args = parser.parse_args(argv)
    r = run(args.root.resolve(), args.catalogue, prune=not args.keep_stale, merge=args.merge)
    print(f"converted {r.converted} tr() pairs, wrapped {r.wrapped} error messages")
    print(f"changed {len(r.changed)} files")
    sections = [
        ("could not convert (convert by hand)", r.not_converted),
        ("placeholders differ between English and French", r.placeholder_mismatch),
        ("same msgid, different French (kept the first)", r.conflicts),
        ("msgids without French (add them to the catalogue)", r.no_french),
    ]
    for title, items in sections:
        if items:
            print(f"\n{title}: {len(items)}")
            for item in items:
                print(f"  {item}")
    if r.stale:
        verb = "kept" if args.keep_stale else "removed"
        print(f"\nstale catalogue entries {verb}: {len(r.stale)}")
        for msgid in r.stale:
            print(f"  {msgid!r}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
