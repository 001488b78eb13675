"""The ``qcbrl`` command.

Subcommands are plugged in by every qcbrl package through the ``qcbrl.commands``
entry-point group, so that qcbrl_core never imports the simulator or rclpy.
An entry point named ``"bench.retrieval"`` is run as ``qcbrl bench retrieval ...``;
its target is a ``main(argv: list[str]) -> int`` function that parses the rest.
A group name alone (``qcbrl bag``, ``qcbrl bag --help``) lists the group's subcommands.

Output into a closed pipe (``qcbrl bag info X | head``) ends the command quietly with the exit
status of a process killed by SIGPIPE (141), as other Unix tools do, instead of a traceback.
"""

from __future__ import annotations

import os
import signal
import sys
from importlib.metadata import EntryPoint, entry_points

GROUP = "qcbrl.commands"
HELP = ("-h", "--help")
#: Exit status after the reader of stdout went away (128 + SIGPIPE, like a tool killed by it).
BROKEN_PIPE_STATUS = 128 + signal.SIGPIPE

Commands = dict[tuple[str, ...], EntryPoint]


def _commands() -> Commands:
    return {tuple(ep.name.split(".")): ep for ep in entry_points(group=GROUP)}


def _usage(commands: Commands) -> str:
    lines = ["usage: qcbrl COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  qcbrl {' '.join(name)}" for name in sorted(commands)]
    lines += ["", "Run 'qcbrl COMMAND --help' for the options of one command."]
    return "\n".join(lines)


def _summary(ep: EntryPoint) -> str:
    """The first line of a subcommand's docstring (without reST backquotes), or ''."""
    try:
        doc = ep.load().__doc__ or ""
    except Exception as err:  # a broken plugin must not hide the others' help
        return f"(cannot load {ep.value}: {err})"
    first = doc.strip().splitlines()[0] if doc.strip() else ""
    return first.replace("``", "")


def _group_usage(prefix: tuple[str, ...], commands: Commands) -> str:
    """The help of a command group: its subcommands, each with its summary line."""
    group = " ".join(prefix)
    members = sorted(name for name in commands if name[: len(prefix)] == prefix)
    width = max(len(" ".join(name)) for name in members)
    lines = [f"usage: qcbrl {group} SUBCOMMAND [ARGS...]", "", f"subcommands of qcbrl {group}:"]
    for name in members:
        command, summary = f"qcbrl {' '.join(name)}", _summary(commands[name])
        if summary.startswith(command):  # the docstring starts with the usage line: show it
            lines.append(f"  {summary}")
        else:
            lines.append(f"  {command:<{width + 6}}  {summary}".rstrip())
    lines += ["", f"Run 'qcbrl {group} SUBCOMMAND --help' for the options of one subcommand."]
    return "\n".join(lines)


def _group_of(argv: list[str], commands: Commands) -> tuple[str, ...] | None:
    """The longest prefix of ``argv`` that is a command group (a prefix of longer commands)."""
    for length in range(min(len(argv), 2), 0, -1):
        prefix = tuple(argv[:length])
        if any(len(name) > length and name[:length] == prefix for name in commands):
            return prefix
    return None


def _dispatch(argv: list[str]) -> int:
    commands = _commands()
    if not argv or argv[0] in HELP:
        print(_usage(commands))
        return 0
    for length in range(min(len(argv), 3), 0, -1):
        ep = commands.get(tuple(argv[:length]))
        if ep is not None:
            result = ep.load()(argv[length:])
            return int(result or 0)
    group = _group_of(argv, commands)
    if group is not None:
        rest = argv[len(group) :]
        if not rest or rest[0] in HELP:
            print(_group_usage(group, commands))
            return 0
        print(f"qcbrl: unknown command {' '.join(argv[: len(group) + 1])!r}\n", file=sys.stderr)
        print(_group_usage(group, commands), file=sys.stderr)
        return 2
    print(f"qcbrl: unknown command {' '.join(argv[:2])!r}\n", file=sys.stderr)
    print(_usage(commands), file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``argv`` to the longest matching registered subcommand."""
    try:
        status = _dispatch(list(sys.argv[1:] if argv is None else argv))
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
    except BrokenPipeError:
        # Nobody reads stdout any more: send what Python still holds to /dev/null, so that the
        # flush at exit does not raise again, and end as a SIGPIPE'd tool would.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return BROKEN_PIPE_STATUS
    return status


if __name__ == "__main__":
    sys.exit(main())
