"""The one error type that means "the user's input is wrong": the CLI prints its message on one
line and exits with status 2. Anything else escaping the CLI is an internal error (status 1)."""


class LessonError(Exception):
    """Bad input. The message names the file (or option) and what is wrong with it."""


def near_miss(word: str, valid) -> str:
    """' (did you mean 'x'?)' when a valid word is close to `word`, else ''."""
    import difflib

    close = difflib.get_close_matches(word, list(valid), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


_WARNED: set = set()  # the warnings this command has printed


def new_command() -> None:
    """A command starts (lesson_app.cli.main): its warnings are its own."""
    _WARNED.clear()


def warn(message: str) -> None:
    """A warning: one line on stderr; the command goes on (and exits 0). Each once a command: a
    map read for the check of the input and again by the renderer warns once."""
    import sys

    if message in _WARNED:
        return
    _WARNED.add(message)
    print(f"lesson-app: warning: {message}", file=sys.stderr)
