"""The ``ddmr`` subcommands, one module each, named by the subcommand.

Each module exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the parser's default; :mod:`ddmr.cli` only
assembles them and owns the error contract (one line, exit status 2).
Options shared by several commands live in :mod:`ddmr.commands.flags`
(argparse types and the flags made from a configuration dataclass's field
metadata) and :mod:`ddmr.commands.can_options` (the bus, the robot, the
real-time priority). Nothing outside this package parses arguments.
"""
