"""The ``frbd`` command line: the root group, its error handling and its plugins.

Only the command modules print or exit. Every user error (bad value, unknown name, unreadable
file) is reported as one line ``frbd: error: ...`` on stderr with exit code 2, never a traceback.

The command tree is assembled here without importing any command module until it is used:

* frbd_data's own commands (``bearing``, ``simulate``, ``sweep``, ``dataset``, ``calibrate``)
  are listed in :data:`BUILTIN_COMMANDS`;
* every other package adds its commands through the entry-point group ``frbd.commands``
  (``name = "package.module:command"`` in its ``pyproject.toml``), as click and flask plugins do.
  The ``classify`` package registers ``diagnose``, ``train``, ``evaluate``, ``benchmark``,
  ``reproduce`` and ``quickstart`` that way.

So ``frbd_data`` never imports the packages built on it; it finds them at run time. A command
module defines plain click commands and may use :class:`FrbdGroup`, :func:`echo_json` and
:func:`plugin` from here. A new entry point is seen after the package is reinstalled
(``pip install -e .``).
"""

from __future__ import annotations

import importlib
import json
import os
import sys
from importlib.metadata import entry_points

import click

from frbd_data import __version__
from frbd_data.errors import FrbdError, UnknownNameError

__all__ = ["BUILTIN_COMMANDS", "FrbdGroup", "echo_json", "fail", "main", "plugin"]

USER_ERRORS = (FrbdError, UnknownNameError, ValueError, TypeError, KeyError, OSError)

#: Entry-point group through which other packages add ``frbd`` subcommands.
COMMANDS_GROUP = "frbd.commands"

#: frbd_data's own subcommands: name -> "module:attribute" (imported on first use).
BUILTIN_COMMANDS = {
    "bearing": "frbd_data.cli.bearing:bearing",
    "simulate": "frbd_data.cli.simulate:simulate",
    "sweep": "frbd_data.cli.sweep:sweep",
    "dataset": "frbd_data.cli.sweep:dataset",
    "calibrate": "frbd_data.cli.calibrate:calibrate",
}


def fail(message: str) -> None:
    """Print one error line and exit 2."""
    click.echo(f"frbd: error: {message}", err=True)
    sys.exit(2)


class FrbdGroup(click.Group):
    """A click group that turns user errors into one line and exit code 2."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise
        except KeyboardInterrupt:
            click.echo("frbd: interrupted", err=True)
            sys.exit(130)
        except BrokenPipeError:
            # the reader went away (frbd ... | head): stop quietly, as Unix tools do
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            sys.exit(141)
        except USER_ERRORS as exc:
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            if isinstance(exc, KeyError) and not isinstance(exc, UnknownNameError):
                msg = f"missing key {msg}"
            fail(msg)


def _load(target: str, what: str):
    """The object named by ``"package.module:attribute"``."""
    module, _, attr = target.partition(":")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _plugin_commands() -> dict[str, str]:
    """Subcommands registered by other packages (entry-point group ``frbd.commands``)."""
    return {ep.name: ep.value for ep in entry_points(group=COMMANDS_GROUP) if ep.name not in BUILTIN_COMMANDS}


class RootGroup(FrbdGroup):
    """The ``frbd`` group: built-in commands plus the plugins', each imported when it is used."""

    def _targets(self) -> dict[str, str]:
        return {**BUILTIN_COMMANDS, **_plugin_commands()}

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(self._targets()) | set(self.commands))

    def get_command(self, ctx: click.Context, name: str):
        if name in self.commands:
            return self.commands[name]
        target = self._targets().get(name)
        if target is None:
            return None
        try:
            cmd = _load(target, "command")
        except Exception as exc:  # a broken plugin must not take the other commands down
            click.echo(f"frbd: warning: command {name!r} ({target}) cannot be loaded: {exc}", err=True)
            return None
        if not isinstance(cmd, click.Command):
            click.echo(f"frbd: warning: {target} is not a click command; {name!r} ignored", err=True)
            return None
        return cmd


def plugin(group: str, name: str):
    """The object another package registered as entry point ``name`` of ``group``.

    frbd_data uses this for what only an upper layer can provide, e.g. ``frbd simulate --plot``
    takes the ``simulation`` plot of the ``frbd.plots`` group (classify draws the envelope
    spectrum as its diagnoser sees it). Raises :class:`FrbdError` when nothing is registered.
    """
    for ep in entry_points(group=group):
        if ep.name == name:
            return ep.load()
    raise FrbdError(f"no {name!r} entry point in group {group!r}: is frbd installed (pip install -e .)?")


@click.group(cls=RootGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="frbd")
def main() -> None:
    """frbd: rolling-bearing physics into labelled vibration data and diagnoses.

    SI units throughout; speeds in rpm. Run ``frbd COMMAND --help`` for each command.
    """


def physics_option(default: str | None = "v1", extra_help: str = ""):
    """The ``--physics`` option of the commands that simulate (frbd simulate, benchmark, reproduce
    paper): a preset of :data:`frbd_data.physics.presets.PHYSICS`."""
    from frbd_data.physics.presets import PHYSICS, PHYSICS_OPTION_HELP

    return click.option(
        "--physics",
        type=click.Choice(PHYSICS),
        default=default,
        show_default=default is not None,
        help=PHYSICS_OPTION_HELP + extra_help,
    )


def echo_json(obj) -> None:
    """Print ``obj`` as indented JSON (numpy scalars and arrays as plain numbers and lists)."""
    click.echo(json.dumps(obj, indent=2, sort_keys=False, default=_json_default))


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, os.PathLike):
        return os.fspath(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
