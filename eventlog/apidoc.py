"""The API reference (``docs/api.md``) rendered from the public names' signatures and docstrings.

``python -m eventlog.apidoc > docs/api.md`` rewrites it; ``tests/test_docs.py`` checks it is current.
"""

from __future__ import annotations

import inspect
from types import GenericAlias
from typing import Any

import eventlog

HEADER = """# API reference

Everything `import eventlog` offers (its `__all__`); every other module is private. Generated from the
docstrings by `python -m eventlog.apidoc > docs/api.md`.
"""


ALIASES = {"Output": "`tuple[str, Event]`: what a consumer's ``on_event`` and ``finish`` yield, (topic, event)."}
"""The documentation of the public type aliases (an alias has no docstring of its own)."""


def _doc(obj: Any) -> str:
    return inspect.cleandoc(obj.__doc__ or "").strip()


def _signature(obj: Any) -> str:
    """``(a: int, *, b: str = 'x') -> T`` with the annotations as written (they are strings here)."""
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return "(...)"
    params = [p.replace(annotation=p.annotation if p.annotation is p.empty else _Raw(p.annotation))
              for p in signature.parameters.values()]
    ret = signature.return_annotation
    return str(signature.replace(parameters=params,
                                 return_annotation=ret if ret is signature.empty else _Raw(ret)))


class _Raw(str):
    """An annotation shown as its text (``repr`` without quotes)."""

    def __new__(cls, annotation: Any) -> _Raw:
        text = annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)
        return super().__new__(cls, text)

    def __repr__(self) -> str:
        return str(self)


def _members(cls: type) -> list[str]:
    lines = []
    for name, member in sorted(vars(cls).items()):
        if name.startswith("_") and name not in ("__init__",):
            continue
        if isinstance(member, property):
            lines.append(f"- `{name}` (property): {_doc(member).splitlines()[0] if _doc(member) else ''}".rstrip(": "))
        elif inspect.isfunction(member) and name != "__init__":
            first = _doc(member).split("\n\n")[0].replace("\n", " ")
            lines.append(f"- `{name}{_signature(member)}`" + (f": {first}" if first else ""))
    return lines


def render() -> str:
    """The whole reference as Markdown."""
    parts = [HEADER]
    for name in sorted(eventlog.__all__, key=str.lower):
        obj = getattr(eventlog, name)
        if name == "__version__":
            parts.append(f"## `__version__`\n\n`{obj}`: the package version, recorded in every file's provenance.\n")
            continue
        if isinstance(obj, GenericAlias):
            parts.append(f"## `eventlog.{name}` (type)\n\n{ALIASES[name]}\n")
            continue
        kind = "class" if inspect.isclass(obj) else "function"
        title = f"## `eventlog.{name}{_signature(obj)}` ({kind})"
        body = [title, "", _doc(obj)]
        if inspect.isclass(obj):
            members = _members(obj)
            body += ["", *members] if members else []
        parts.append("\n".join(body).rstrip() + "\n")
    return "\n".join(parts)


if __name__ == "__main__":
    print(render(), end="")
