"""The one base class of bad-input errors (the CLI exits 2 on it, printing the message)."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: an invalid scenario key, option, file or output path; the message names it."""


__all__ = ["InputError"]
