"""The ``frbd`` subcommands of classify: ``diagnose``, ``train``, ``evaluate``, ``benchmark``,
``reproduce`` and ``quickstart``.

They are plain click commands, registered in ``pyproject.toml`` under the entry-point group
``frbd.commands`` and found by the ``frbd`` group of :mod:`frbd_data.cli` at run time.
"""

import click

#: ``--method`` of ``frbd diagnose`` and ``frbd evaluate``: the rules' signal processing.
method_option = click.option(
    "--method",
    default="cpw",
    show_default=True,
    help="The rules' signal processing (Smith & Randall 2015): cpw (cepstrum pre-whitening), raw, drs "
    "(discrete/random separation); a list such as cpw,drs tries the next one only where the ones "
    "before find nothing on a machine.",
)
