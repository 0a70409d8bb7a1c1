"""The package's error type: bad input that the CLI reports in one sentence with exit code 2."""


class MorphbenchError(ValueError):
    """A user-facing error: the message is one clear sentence, shown without a traceback."""
