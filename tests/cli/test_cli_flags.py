"""Options made from a dataclass's fields (``ddmr.commands.flags``).

A throw-away configuration stands in for ``RunConfig``: each field with no
``flag: None`` must become an option of its type, its help must show the
field's own default, and the parsed values must build the dataclass again.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import pytest

from ddmr.can.runner import RunConfig
from ddmr.cli import ArgumentParser, build_parser
from ddmr.commands.flags import add_fields, field_values, option_fields


class Mode(enum.Enum):
    SLOW = "slow"
    FAST = "fast"


@dataclass(frozen=True)
class Config:
    hidden: object = field(default=None, metadata={"flag": None})
    timeout: float = field(default=0.5, metadata={"help": "s"})
    count: int = field(default=3, metadata={"help": "tries", "min": 1})
    limit: float | None = field(default=None, metadata={"default_help": "none"})
    mode: Mode = field(default=Mode.SLOW, metadata={"help": "how"})
    start: tuple[float, float] = field(default=(1.0, 2.0), metadata={"metavar": ("X", "Y")})
    kind: str = field(default="a", metadata={"choices": lambda: ("a", "b")})


def _parser() -> ArgumentParser:
    p = ArgumentParser(prog="t")
    add_fields(p, Config)
    return p


def test_every_field_but_the_hidden_one_is_an_option() -> None:
    assert option_fields(Config) == ["timeout", "count", "limit", "mode", "start", "kind"]
    assert Config(**field_values(_parser().parse_args([]), Config)) == Config()


def test_parsed_values_build_the_dataclass() -> None:
    args = _parser().parse_args(
        ["--timeout", "2", "--count", "4", "--limit", "0.1", "--mode", "fast",
         "--start", "3", "4", "--kind", "b"]
    )  # fmt: skip
    assert Config(**field_values(args, Config)) == Config(
        timeout=2.0, count=4, limit=0.1, mode=Mode.FAST, start=(3.0, 4.0), kind="b"
    )


def test_help_shows_each_fields_default() -> None:
    text = " ".join(_parser().format_help().split())
    for shown in ("s (default: 0.5)", "tries (default: 3)", "default: none", "how (default: slow)",
                  "--start X Y default: 1.0 2.0", "{a,b}"):  # fmt: skip
        assert shown in text, shown


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--count", "0"], "argument --count: must be an integer >= 1"),
     (["--mode", "medium"], "argument --mode: invalid choice"),
     (["--kind", "c"], "argument --kind: invalid choice")],
)  # fmt: skip
def test_bad_values_are_argparse_errors(argv, message, capsys) -> None:
    with pytest.raises(SystemExit) as e:
        _parser().parse_args(argv)
    assert e.value.code == 2 and message in capsys.readouterr().err


def test_ddmr_run_has_an_option_for_every_run_config_field_that_is_one() -> None:
    """A field added to RunConfig is an option of ``ddmr run`` by itself."""
    run = build_parser()._subparsers._group_actions[0].choices["run"]  # type: ignore[union-attr]
    dests = {a.dest for a in run._actions}
    assert set(option_fields(RunConfig)) <= dests
