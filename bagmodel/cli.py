"""The project's command lines share one way of saying they were used wrongly.

Every usage error, whether argparse finds it (a missing option, a value that does not
convert) or the program does (a preset that is not defined, a range), is one line on
stderr, ``<prefix><message>``, and exit status 2.  No usage block, no traceback:

    parser = OneLineParser(prog="...", error_prefix="biaxial.py: error: ")
    parser.add_argument("--delta", type=argument_type(number, "--delta", lo=0, hi=90))
    ...
    parser.error("--preset='x' is not defined (accepted: smoke, fast)")   # one line, exit 2

The value checks themselves (:func:`bagmodel.case_identity.number` and its kind) are plain
functions raising ValueError, so code that is not a command line uses the same checks and
the same messages; :func:`argument_type` hands them to argparse.
"""
from __future__ import annotations

import argparse
import sys

USAGE_ERROR_EXIT = 2


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose every error is the single line ``error_prefix + message`` on
    stderr, then exit status 2 (SystemExit).  ``error_prefix`` defaults to ``"<prog>: error: "``."""

    def __init__(self, *args, error_prefix=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.error_prefix = f"{self.prog}: error: " if error_prefix is None else error_prefix

    def error(self, message):
        """Write ``message`` as one line and exit 2 (argparse calls this for its own errors too)."""
        text = " ".join(str(message).split())          # one line, whatever the message holds
        sys.stderr.write(f"{self.error_prefix}{text}\n")
        sys.stderr.flush()
        raise SystemExit(USAGE_ERROR_EXIT)


def argument_type(check, name, **kwargs):
    """An argparse ``type=`` from a check ``check(name, text, **kwargs) -> value`` that raises
    ValueError with its own message: argparse then prints that message unchanged (it would
    replace a plain ValueError's by "invalid <type> value")."""
    def convert(text):
        try:
            return check(name, text, **kwargs)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    convert.__name__ = getattr(check, "__name__", "value")
    return convert
