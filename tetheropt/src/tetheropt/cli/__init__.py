"""The ``tetheropt`` command: :mod:`~tetheropt.cli.main` (solve, simulate, plot, scenario),
:mod:`~tetheropt.cli.sweep`, :mod:`~tetheropt.cli.studies` (multistart, reproduce) and the
shared options and exit codes in :mod:`~tetheropt.cli.common`."""

from .main import main

__all__ = ["main"]
