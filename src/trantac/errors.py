"""The project's error for bad input that the user can fix.

`UserError` carries one line that names the problem and what to do; the `trantac` command
prints it after `trantac <command>: error:` and exits with code 2, without a traceback.
Library code raises it where the fault is plainly the caller's input (an unknown name, a
path that is not what it should be); a bug raises anything else and keeps its traceback.
"""

from __future__ import annotations


class UserError(Exception):
    """Bad input: a missing file, an unknown name, a refused checkpoint. One line."""


def message_of(exc: BaseException) -> str:
    """An exception's one-line message: a KeyError's own text without the quotes that
    str() puts around it, any other exception's str()."""
    if isinstance(exc, KeyError) and len(exc.args) == 1:
        return str(exc.args[0])
    return str(exc)
