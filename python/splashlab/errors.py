"""The exceptions the library raises, with the library's own message.

``InputError`` is bad input: a file, field, byte offset or argument that is not what was expected
(exit status 2 on the command line). The message names the file and the field, or the argument.
"""


class SplashlabError(Exception):
    """A failure of the library that is not the input's fault (exit status 1 on the command line)."""


class InputError(SplashlabError, ValueError):
    """Bad input: the message names the file and the field (or the argument) and what was expected."""


__all__ = ["SplashlabError", "InputError"]
