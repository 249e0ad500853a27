"""Argparse types shared by the commands, and flags made from a dataclass's fields.

A configuration dataclass (``RunConfig``, ``Spreads``, ...) says once what
each field is; :func:`add_fields` turns its fields into options, so that a
field added to the dataclass is an option of every command built on it, and
a help string shows the field's own default instead of repeating it. The
field's ``metadata`` may hold:

- ``help``: what the value is, with its unit (``"s"``, ``"rev/s"``);
- ``flag``: the option's name (default ``--`` and the field's name with
  hyphens), or ``None`` for a field that is not an option (it comes from a
  robot file, or is an object no command line can spell);
- ``choices``: the allowed strings, or a callable returning them (a registry
  read when the parser is built);
- ``metavar``, ``type``: as argparse's, when the field's type does not say;
- ``min``: for an integer, the least allowed (an argparse error below it);
- ``default_help``: how the help names a ``None`` default (``"a quarter of
  vel_limit"``);
- ``group``: the argument group's key (its title is the command's to give).

The option's ``dest`` is the field's name, so :func:`field_values` reads the
parsed values back by name. Naming: every flag is the field's name in
kebab case; one word for one thing across commands (see CONTRIBUTING.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import enum
import os
import types
import typing
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Union

__all__ = [
    "add_fields",
    "add_timing",
    "field_values",
    "name",
    "nonnegative_int",
    "option_fields",
    "output_file",
    "positive_int",
]


def name(text: str) -> str:
    """A trajectory, law or gain name: hyphens are the spelling, underscores are accepted."""
    return text.strip().replace("_", "-")


def _integer(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < low:
        raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (a count of rows, runs, ...)."""
    return _integer(text, 1)


def nonnegative_int(text: str) -> int:
    """An integer >= 0 (a seed, a count that may be zero)."""
    return _integer(text, 0)


def output_file(text: str) -> Path:
    """A file to write: checked while parsing, so that a typo in its folder does
    not cost the run that was to fill it."""
    path = Path(text)
    folder = path.parent
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a file")
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"no folder {str(folder)!r} to write {path.name!r} in")
    if not os.access(folder, os.W_OK):
        raise argparse.ArgumentTypeError(f"folder {str(folder)!r} is not writable")
    return path


def add_timing(p: argparse.ArgumentParser, duration: float | None, what: str = "") -> None:
    """``--duration`` (s of robot time) and ``--dt`` (the control period, s):
    the simulating commands' one spelling of a run's length and step."""
    shown = f"{duration:g}" if duration is not None else what
    p.add_argument(
        "--duration", type=float, default=duration, help=f"s of robot time (default: {shown})"
    )
    p.add_argument(
        "--dt", type=float, default=0.01, help="the control period, s (default: %(default)s)"
    )


# --- flags from field metadata ------------------------------------------------------------


def _optional(hint: Any) -> tuple[Any, bool]:
    """(the type inside ``X | None``, whether None was allowed)."""
    origin = typing.get_origin(hint)
    if origin is Union or origin is types.UnionType:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return (args[0] if len(args) == 1 else hint), len(args) < len(typing.get_args(hint))
    return hint, False


def _show(value: Any) -> str:
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, tuple):
        return " ".join(_show(v) for v in value)
    return str(value)


def _option(f: dataclasses.Field[Any], hint: Any, default: Any) -> tuple[list[str], dict[str, Any]]:
    """The argparse name and keywords of field ``f``."""
    meta = f.metadata
    flag = meta.get("flag", "--" + f.name.replace("_", "-"))
    kw: dict[str, Any] = {"dest": f.name, "default": default}
    inner, _ = _optional(hint)
    choices = meta.get("choices")
    if callable(choices):
        choices = choices()
    if isinstance(inner, type) and issubclass(inner, enum.Enum):
        choices = choices or [m.value for m in inner]
        kw["default"] = default.value if isinstance(default, enum.Enum) else default
    if inner is bool:
        kw["action"] = argparse.BooleanOptionalAction
    elif typing.get_origin(inner) is tuple:
        items = typing.get_args(inner)
        kw["nargs"] = len(items)
        kw["type"] = meta.get("type", items[0])
    elif choices is not None:
        kw["choices"] = tuple(choices)
        kw["type"] = meta.get("type", str)
    elif inner is int and "min" in meta:
        low = meta["min"]
        kw["type"] = lambda text: _integer(text, low)
        kw.setdefault("metavar", f.name.upper())
    elif inner in (int, float, str):
        kw["type"] = meta.get("type", inner)
    elif "type" in meta:
        kw["type"] = meta["type"]
    else:
        raise TypeError(f"field {f.name} ({hint!r}) needs metadata 'type' or 'flag': None")
    if "metavar" in meta:
        kw["metavar"] = meta["metavar"]
    text = meta.get("help", "").replace("%", "%%")
    shown = meta.get("default_help") if default is None else _show(kw["default"])
    if shown is not None:
        text = f"{text} (default: {shown})" if text else f"default: {shown}"
    kw["help"] = text
    return [flag], kw


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def option_fields(cls: type, skip: Iterable[str] = ()) -> list[str]:
    """The fields of dataclass ``cls`` that are options, in order: every
    init field but those whose metadata says ``flag: None`` and those in ``skip``."""
    skipped = set(skip)
    return [
        f.name
        for f in dataclasses.fields(cls)
        if f.init and f.name not in skipped and f.metadata.get("flag", "") is not None
    ]


def _group(parser: argparse.ArgumentParser, title: str) -> argparse._ArgumentGroup:
    """The parser's argument group of that title (one per title, whichever
    dataclass's fields go in it)."""
    for g in parser._action_groups:
        if g.title == title:
            return g
    return parser.add_argument_group(title)


def add_fields(
    parser: argparse.ArgumentParser,
    cls: type,
    *,
    groups: Mapping[str, str] | None = None,
    defaults: Mapping[str, Any] | None = None,
    helps: Mapping[str, str] | None = None,
    skip: Iterable[str] = (),
    unset: bool = False,
    group: argparse._ArgumentGroup | None = None,
) -> list[str]:
    """One option per field of dataclass ``cls`` (save those with ``flag: None``
    and those in ``skip``); returns the fields added, in order.

    ``defaults`` replaces a field's default on this command line (``ddmr run
    --duration`` defaults to the trajectory's period, not the field's 60 s),
    and ``helps`` the text then shown for it; ``groups`` titles the argument
    groups the fields' ``group`` metadata names, and ``group`` takes every
    option otherwise. With ``unset``, every option defaults to None (so that
    a command can tell what was given: ``--seed`` without ``--monte-carlo``
    is an error) while its help still shows the field's default.
    """
    hints = typing.get_type_hints(cls)
    made: dict[str, argparse._ArgumentGroup] = {}
    added = []
    chosen = set(option_fields(cls, skip))
    for f in dataclasses.fields(cls):
        if f.name not in chosen:
            continue
        default = (defaults or {}).get(f.name, _default(f))
        names, kw = _option(f, hints[f.name], default)
        if unset:
            kw["default"] = None
        if helps and f.name in helps:
            kw["help"] = helps[f.name]
        where: Any = group or parser
        key = f.metadata.get("group")
        if key is not None and groups and key in groups:
            where = made.get(key) or made.setdefault(key, _group(parser, groups[key]))
        where.add_argument(*names, **kw)
        added.append(f.name)
    return added


def field_values(
    args: argparse.Namespace, cls: type, skip: Iterable[str] = (), unset: bool = False
) -> dict[str, Any]:
    """The parsed values of ``cls``'s options (:func:`add_fields` with the same
    ``skip``), as ``cls``'s keywords: an enum field's string becomes its
    member, a tuple field's list a tuple. With ``unset``, only the options
    given (the dataclass's defaults fill in the rest)."""
    hints = typing.get_type_hints(cls)
    out: dict[str, Any] = {}
    for n in option_fields(cls, skip):
        v = getattr(args, n)
        if unset and v is None:
            continue
        inner, _ = _optional(hints[n])
        if v is not None and isinstance(inner, type) and issubclass(inner, enum.Enum):
            v = inner(v)
        elif isinstance(v, list):
            v = tuple(v)
        out[n] = v
    return out
