"""TOML reading with errors that name the file and the line."""

from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from lesson_app.errors import LessonError
from lesson_app.input_files import read_bytes
from lesson_app.resources import display_path


def load_toml(path: Path, empty: str = "is empty (0 bytes)") -> dict:
    """The file's tables; `empty` is what an empty file is told (an empty TOML file parses, to
    nothing, which no caller wants)."""
    path = Path(path)
    # A folder, a device, a pipe, an unreadable, empty or changing file: said before parsing.
    data = read_bytes(path, empty=empty)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise LessonError(f"{display_path(path)}: cannot read ({e})") from None
    return loads_toml(text, display_path(path))


def loads_toml(text: str, where: str) -> dict:
    """TOML text's tables; `where` names it in the error."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        # tomllib's message already ends with "(at line L, column C)"
        raise LessonError(f"{where}: TOML syntax error: {e}") from None
    except ValueError as e:  # an integer of more digits than Python converts (4300)
        raise LessonError(f"{where}: a number too long to read "
                          f"({str(e).split(';')[0]})") from None
