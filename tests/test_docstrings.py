"""Every public function and method of the documented modules names each parameter of
its signature in its numpydoc ``Parameters`` section (as python-control's
``docstrings_test.py``); class constructors in ``Parameters`` or, for dataclasses, in
``Attributes``. The modules are those of the API reference (``docs/api``)."""

from __future__ import annotations

import importlib
import inspect
import re
import warnings
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString

API = Path(__file__).resolve().parents[1] / "docs" / "api"


def documented_modules() -> list[str]:
    names: list[str] = []
    for page in sorted(API.glob("*.rst")):
        names += re.findall(r"^\.\. automodule:: (\S+)", page.read_text(), re.M)
    return sorted(set(names))


def _documented(doc: str | None, sections: tuple[str, ...]) -> set[str]:
    if not doc:
        return set()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parsed = NumpyDocString(inspect.cleandoc(doc))
    out: set[str] = set()
    for section in sections:
        for item in parsed[section]:
            for name in item.name.split(","):
                out.add(name.strip().lstrip("*"))
    return out


def _parameters(fn: object) -> list[str]:
    try:
        sig = inspect.signature(fn)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]


def public_callables() -> list[tuple[str, object, tuple[str, ...]]]:
    found: list[tuple[str, object, tuple[str, ...]]] = []
    for mod_name in documented_modules():
        mod = importlib.import_module(mod_name)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod_name:
                continue
            if inspect.isfunction(obj):
                found.append((f"{mod_name}.{name}", obj, ("Parameters",)))
            elif inspect.isclass(obj):
                sections = ("Parameters", "Attributes", "Other Parameters")
                protocol = getattr(obj, "_is_protocol", False)  # no constructor of its own
                if not protocol and (
                    "__init__" in vars(obj) or hasattr(obj, "__dataclass_fields__")
                ):
                    found.append((f"{mod_name}.{name}", obj, sections))
                for meth_name, meth in vars(obj).items():
                    if meth_name.startswith("_") or not inspect.isfunction(meth):
                        continue
                    found.append((f"{mod_name}.{name}.{meth_name}", meth, ("Parameters",)))
    return found


def test_the_reference_covers_the_new_api() -> None:
    mods = documented_modules()
    for name in ("geeros", "geeros.sim.engine", "geeros.sim.result", "geeros.gym.envs",
                 "geeros.params", "geeros.sim.sensors", "geeros.control.controllers",
                 "geeros.control.estimators", "geeros.control.design",
                 "geeros.control.design_result", "geeros.control.blocks",
                 "geeros.control.design_inputs"):  # fmt: skip
        assert name in mods
    assert len(public_callables()) >= 170  # 177 when the control and sensor modules joined


def _id(value: object) -> str:
    return value if isinstance(value, str) else ""


@pytest.mark.parametrize("qualname, obj, sections", public_callables(), ids=_id)
def test_parameters_are_documented(qualname: str, obj: object,
                                   sections: tuple[str, ...]) -> None:  # fmt: skip
    params = _parameters(obj)
    if not params:
        return
    doc = obj.__doc__ if not inspect.isclass(obj) else (obj.__doc__ or "")
    missing = [p for p in params if p not in _documented(doc, sections)]
    assert not missing, f"{qualname}: parameters not in its docstring: {missing}"
