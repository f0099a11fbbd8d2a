"""The generated kernels are what the derivation gives, and importing geeros needs no SymPy."""

from __future__ import annotations

import subprocess
import sys

import geeros.codegen


def test_committed_kernels_are_regenerated_exactly() -> None:
    # Regenerates _kernels.py and _kernels.c in memory from geeros.model.symbolic and
    # compares them byte for byte with the committed files (python -m geeros.codegen).
    assert geeros.codegen.main(["--check"]) == 0


def test_check_fails_on_a_stale_kernel(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # The check must be able to fail: point it at a copy with one changed character.
    for name in ("_kernels.py", "_kernels.c"):
        text = (geeros.codegen.KERNEL_DIR / name).read_text()
        (tmp_path / name).write_text(text.replace("out[", "out [", 1) if name.endswith(".py")
                                     else text)  # fmt: skip
    monkeypatch.setattr(geeros.codegen, "KERNEL_DIR", tmp_path)
    assert geeros.codegen.main(["--check"]) == 1


def test_import_does_not_load_sympy() -> None:
    # SymPy is an optional dependency (offline derivation only); the numeric package must
    # not import it. A fresh interpreter, so that other tests' imports do not count.
    code = (
        "import sys, geeros, geeros.model.numeric, geeros.linear, geeros.params; "
        "print(sorted(m for m in sys.modules if m == 'sympy' or m.startswith('sympy.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)  # fmt: skip
    assert out.stdout.strip() == "[]", out.stdout
