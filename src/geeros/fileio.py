"""Atomic file writes and owned output directories: a user's file is either the old one
or the whole new one, and a directory is replaced only if geeros wrote all of it.

Every file geeros writes (parameter sets, errata, results, reports, recordings, compiled
kernels) goes through here: it is written under a temporary name in the target's own
directory (same file system, so the final :func:`os.replace` is atomic) and moved into
place only once complete; on any error, or a kill, the temporary file is removed (or, after
a kill -9, left as a dot-file that never shadows the target).

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text_atomic(d / "a.txt", "hello").read_text()
'hello'
>>> with AtomicFile(d / "b.csv") as f:
...     _ = f.write("t,x\\n")
>>> (d / "b.csv").read_text()
't,x\\n'
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from geeros.errors import GeerosInputError
from geeros.i18n import _t


def _temp_path(target: Path, parents: bool) -> Path:
    """A fresh temporary name beside ``target``, keeping its suffix (some writers, such as
    Pillow, choose the format by it); ``parents`` creates missing directories."""
    if parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=target.suffix)
    os.close(fd)
    return Path(tmp)


def atomic_write(path: str | os.PathLike[str], writer: Callable[[Path], Any],
                 parents: bool = False) -> Path:  # fmt: skip
    """Call ``writer(tmp)`` with a temporary path beside ``path``, then move it into place.

    For libraries that write by file name (Parquet, matplotlib, Pillow, a compiler).
    Returns the final path; on any exception the temporary file is removed and the
    target is left as it was. A missing directory is an error (``OSError``) unless
    ``parents``.
    """
    target = Path(path)
    tmp = _temp_path(target, parents)
    try:
        writer(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8",
                      parents: bool = False) -> Path:  # fmt: skip
    """Write ``text`` to ``path`` atomically (nothing half-written)."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding=encoding), parents)


class AtomicFile:
    """A text file open for writing under a temporary name, moved into place by
    :meth:`commit` (as a context manager: on a normal exit; an exception aborts).

    For files written over time, e.g. the twin's recordings.
    """

    def __init__(self, path: str | os.PathLike[str], encoding: str = "utf-8",
                 newline: str | None = "", parents: bool = False) -> None:  # fmt: skip
        self.path = Path(path)
        self.tmp = _temp_path(self.path, parents)
        self.file: IO[str] = self.tmp.open("w", encoding=encoding, newline=newline)

    def write(self, text: str) -> int:
        """Append ``text``."""
        return self.file.write(text)

    def commit(self) -> Path:
        """Close and move into place; returns the final path."""
        if not self.file.closed:
            self.file.close()
            os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Close and remove the temporary file; the target is left as it was."""
        if not self.file.closed:
            self.file.close()
        self.tmp.unlink(missing_ok=True)

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:  # fmt: skip
        if exc_type is None:
            self.commit()
        else:
            self.abort()


# --- Reading a user's files --------------------------------------------------------------

#: Largest text file geeros reads as input (scenario, parameter, study files: a few kB in
#: practice; 20,000 pushes are about 1 MB), bytes.
MAX_INPUT_BYTES = 16 * 1024 * 1024
#: Largest log file ``geeros identify`` reads (a MyViz log of an hour at 100 Hz is ~40 MB).
MAX_LOG_BYTES = 256 * 1024 * 1024
#: Deepest nesting of arrays and inline tables accepted in a TOML input (tomllib recurses).
MAX_TOML_DEPTH = 32


def read_input_text(path: str | os.PathLike[str], what: str,
                    error: type[GeerosInputError] = GeerosInputError,
                    max_bytes: int = MAX_INPUT_BYTES) -> str:  # fmt: skip
    """The text of a user's input file, or ``error`` naming the file and what is wrong.

    Refused: a missing or unreadable path, a directory, anything but a regular file (a
    device such as ``/dev/zero``, a pipe: never read, so never a hang), a file larger than
    ``max_bytes``, and bytes that are not UTF-8 (the message gives the line). A UTF-8 byte
    order mark is dropped. ``what`` names the file's role (``"scenario file"``...).
    """
    p = Path(path)
    name = str(p)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise error(_t("{what} {name!r} does not exist", what=what, name=name)) from None
    except (OSError, ValueError) as exc:  # too long a name, a NUL, permissions, a loop
        why = getattr(exc, "strerror", None) or str(exc)
        raise error(_t(
            "{what} {name!r} cannot be read: {why}",
            what=what,
            name=name,
            why=why
        )) from None  # fmt: skip
    if stat.S_ISDIR(st.st_mode):
        raise error(_t(
            "{what} {name!r} is a directory, not a file",
            what=what,
            name=name
        ))  # fmt: skip
    if not stat.S_ISREG(st.st_mode):
        raise error(_t(
            "{what} {name!r} is not a regular file (a device, pipe or socket)",
            what=what,
            name=name
        ))  # fmt: skip
    if st.st_size > max_bytes:
        raise error(_t(
            "{what} {name!r} is too large ({st_size} bytes; at most {max_bytes})",
            what=what,
            name=name,
            st_size=st.st_size,
            max_bytes=max_bytes
        ))  # fmt: skip
    try:
        with p.open("rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise error(_t(
            "{what} {name!r} cannot be read: {strerror}",
            what=what,
            name=name,
            strerror=exc.strerror
        )) from None  # fmt: skip
    if len(data) > max_bytes:
        raise error(_t(
            "{what} {name!r} is too large (more than {max_bytes} bytes)",
            what=what,
            name=name,
            max_bytes=max_bytes
        ))  # fmt: skip
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise error(_t(
            "{name}:{line}: {what} is not UTF-8 text (byte {start})",
            name=name,
            line=line,
            what=what,
            start=exc.start
        )
                    ) from None  # fmt: skip


def _toml_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` outside strings and comments (an upper bound of what
    tomllib recurses into; table headers count once)."""
    depth = deepest = 0
    quote = ""
    k, n = 0, len(text)
    while k < n:
        ch = text[k]
        if quote:
            if ch == "\\" and quote in ('"', '"""'):
                k += 2
                continue
            if text.startswith(quote, k):
                k += len(quote)
                quote = ""
                continue
        elif ch == "#":
            end = text.find("\n", k)
            k = n if end < 0 else end
            continue
        elif ch in "\"'":
            quote = ch * 3 if text.startswith(ch * 3, k) else ch
            k += len(quote)
            continue
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
        k += 1
    return deepest


def parse_toml_input(
    text: str, source: str, error: type[GeerosInputError] = GeerosInputError
) -> dict[str, Any]:
    """TOML text parsed, or ``error`` naming ``source`` (with tomllib's line and column):
    syntax errors, nesting deeper than :data:`MAX_TOML_DEPTH`, integers too long to convert."""
    depth = _toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise error(_t(
            "{source}: arrays or tables nested {depth} deep (at most {MAX_TOML_DEPTH})",
            source=source,
            depth=depth,
            MAX_TOML_DEPTH=MAX_TOML_DEPTH
        ))  # fmt: skip
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(_t("{source}: invalid TOML: {exc}", source=source, exc=exc)
                    ) from None  # fmt: skip
    except (ValueError, RecursionError) as exc:  # e.g. an integer of over 4300 digits
        raise error(_t("{source}: invalid TOML: {exc}", source=source, exc=exc)
                    ) from None  # fmt: skip


def load_toml_input(
    path: str | os.PathLike[str], what: str, error: type[GeerosInputError] = GeerosInputError
) -> tuple[str, dict[str, Any]]:
    """A user's TOML file: its text and parsed content (:func:`read_input_text`, then
    :func:`parse_toml_input`), every failure as ``error`` naming the file."""
    text = read_input_text(path, what, error)
    return text, parse_toml_input(text, str(path), error)


# --- JSON output ---------------------------------------------------------------------------

#: The key :func:`json_text` adds to a top-level object when it wrote non-finite numbers
#: as ``null``: the list of their paths.
NON_FINITE_KEY = "non_finite_as_null"


def json_safe(value: Any, path: str = "", where: list[str] | None = None) -> Any:
    """``value`` made strict JSON: NaN and infinities as ``None`` (their paths appended to
    ``where``), NumPy arrays and scalars as Python lists and numbers, tuples as lists,
    other objects as their ``str``."""
    import math

    if isinstance(value, dict):
        return {str(k): json_safe(v, f"{path}.{k}" if path else str(k), where)
                for k, v in value.items()}  # fmt: skip
    if isinstance(value, list | tuple):
        return [json_safe(v, f"{path}[{i}]", where) for i, v in enumerate(value)]
    tolist = getattr(value, "tolist", None)  # NumPy arrays and scalars
    if tolist is not None and type(value).__module__ == "numpy":
        return json_safe(tolist(), path, where)
    if isinstance(value, float) and not math.isfinite(value):
        if where is not None:
            where.append(path or "(value)")
        return None
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    return str(value)


def json_text(value: Any, indent: int | None = 2, ensure_ascii: bool = False) -> str:
    """``value`` as strict JSON text (never ``NaN`` or ``Infinity``, which are not JSON).

    Non-finite numbers are written as ``null``; when ``value`` is an object, the paths of
    those numbers are listed under :data:`NON_FINITE_KEY` so a reader knows ``null`` there
    means "not a finite number", not "missing".

    >>> print(json_text({"a": float("nan"), "b": [1.0, float("inf")]}, indent=None))
    {"a": null, "b": [1.0, null], "non_finite_as_null": ["a", "b[1]"]}
    """
    where: list[str] = []
    safe = json_safe(value, "", where)
    if where and isinstance(safe, dict):
        safe[NON_FINITE_KEY] = where
    return json.dumps(safe, indent=indent, ensure_ascii=ensure_ascii, allow_nan=False)


# --- Output directories --------------------------------------------------------------------

#: The marker a tool writes into each output directory it owns: exactly these keys.
MARKER_NAME = ".geeros-output.json"


#: Longest name of an output directory or file: the file system's 255 bytes less room for
#: the temporary names beside it (``.<name>.tmp-<pid>-<random>``).
MAX_OUTPUT_NAME = 200


def check_output_path(path: str | os.PathLike[str], what: str = "output path") -> Path:
    """``path`` if geeros can create it (or replace it) as an output, else a
    :class:`GeerosInputError` saying why, before anything is computed or written.

    Refused: an empty path, a NUL byte, a name longer than :data:`MAX_OUTPUT_NAME` bytes, a
    symbolic link (dangling or not: give the target itself), a path under a regular file,
    and a nearest existing parent that is not a writable directory. Whether an existing
    directory may be replaced is the caller's check (:func:`owned`).
    """
    text = os.fspath(path)
    if not text or "\0" in text:
        raise GeerosInputError(
            _t("{what} {text!r} is empty or holds a NUL byte", what=what, text=text)
        )  # fmt: skip
    p = Path(text)
    long = next((part for part in p.parts if len(os.fsencode(part)) > MAX_OUTPUT_NAME), None)
    if long is not None or len(os.fsencode(text)) > 3000:
        raise GeerosInputError(
            _t(
                "{what} {text!r}...: a name is too long (at most {MAX_OUTPUT_NAME} bytes per "
                "name, 3000 in all)",
                what=what,
                text=text[:60],
                MAX_OUTPUT_NAME=MAX_OUTPUT_NAME
            )
        )  # fmt: skip
    try:
        if p.is_symlink():
            raise GeerosInputError(
                _t(
                    "{what} {text!r} is a symbolic link; give the directory itself",
                    what=what,
                    text=text
                )
            )  # fmt: skip
        parent = p.absolute().parent
        while not parent.exists():
            if parent.is_symlink():  # a dangling link on the way
                raise GeerosInputError(
                    _t(
                        "{what} {text!r}: {parent!r} is a dangling symbolic link",
                        what=what,
                        text=text,
                        parent=str(parent)
                    )
                )  # fmt: skip
            parent = parent.parent
    except OSError as exc:
        why = exc.strerror or str(exc)
        raise GeerosInputError(
            _t("{what} {text!r}: {why}", what=what, text=text, why=why)
        ) from None  # fmt: skip
    if not parent.is_dir():
        raise GeerosInputError(
            _t(
                "{what} {text!r} is under {parent!r}, which is a file, not a directory",
                what=what,
                text=text,
                parent=str(parent)
            )
        )  # fmt: skip
    if not os.access(parent, os.W_OK | os.X_OK):
        raise GeerosInputError(_t(
            "{what} {text!r}: {parent!r} is not writable",
            what=what,
            text=text,
            parent=str(parent)
        ))  # fmt: skip
    return p


def write_marker(directory: Path, kind: str, files: list[str]) -> None:
    """Mark ``directory`` as written by geeros (``kind``, e.g. ``"report"``), listing its
    files: a later run may replace it only if it holds nothing else (:func:`owned`)."""
    write_text_atomic(
        directory / MARKER_NAME,
        json.dumps({"geeros_output": kind, "version": 1, "files": sorted(files)}, indent=1) + "\n",
    )


def owned(directory: Path, kind: str) -> bool:
    """Whether ``directory`` is a previous geeros output of ``kind`` and nothing else.

    Decided by the parsed marker, never by a substring: a JSON object with exactly the
    keys ``geeros_output`` (= ``kind``), ``version`` (= 1) and ``files`` (a list of plain
    names), and every entry of the directory among those files or the marker itself.
    """
    try:
        data = json.loads((directory / MARKER_NAME).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    if not isinstance(data, dict) or set(data) != {"geeros_output", "version", "files"}:
        return False
    files = data["files"]
    if data["geeros_output"] != kind or data["version"] != 1 or not isinstance(files, list):
        return False
    if not all(isinstance(f, str) and f and "/" not in f and f not in (".", "..") for f in files):
        return False
    allowed = {*files, MARKER_NAME}
    return all(entry.name in allowed for entry in directory.iterdir())


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    return True


def temp_dir_beside(target: Path, role: str = "tmp") -> Path:
    """A new hidden directory beside ``target`` (same file system), tagged with this
    process's id so that :func:`clean_stale_temp_dirs` can tell a dead run's leftovers."""
    target.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.{role}-{os.getpid()}-"))


def clean_stale_temp_dirs(target: Path) -> list[Path]:
    """Remove the temporary directories beside ``target`` left by runs that were killed
    (their process is gone); a running one's are kept. Returns what was removed."""
    removed: list[Path] = []
    if not target.parent.is_dir():
        return removed
    pattern = re.compile(rf"\.{re.escape(target.name)}\.(?:tmp|old)-(\d+)-[^/]+")
    for entry in target.parent.iterdir():
        m = pattern.fullmatch(entry.name)
        if m and entry.is_dir() and not entry.is_symlink() and not _pid_alive(int(m.group(1))):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def replace_dir(tmp: Path, out_dir: Path) -> None:
    """Move the complete directory ``tmp`` to ``out_dir``, replacing it if it exists (the
    caller has checked it may, e.g. with :func:`owned`): the old one is renamed aside
    first and removed after, so ``out_dir`` is always whole."""
    if out_dir.exists():
        old = temp_dir_beside(out_dir, "old")
        os.rmdir(old)
        os.rename(out_dir, old)
        try:
            os.rename(tmp, out_dir)
        except BaseException:
            os.rename(old, out_dir)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, out_dir)
