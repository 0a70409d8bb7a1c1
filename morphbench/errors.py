"""The package's error type: bad input that the CLI reports in one sentence with exit code 2."""


EXIT_BAD_INPUT = 2
"""The exit status of every entry point (the CLI, `python -m morphbench.…`, the scripts) on bad input."""


class MorphbenchError(ValueError):
    """A user-facing error: the message is one clear sentence, shown without a traceback."""
