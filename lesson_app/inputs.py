"""Every number that enters from outside, declared once with its range: the command line's
options, command by command, and the scene format's fields, table by table. The CLI's argument
types, the scene loader's checks, the table in docs/robustness.md and the property test over
all of them (tests/test_inputs.py) are made from these declarations. A knob's range lives in its
step file (knobs.py); `--set` is checked there.

A value is refused unless it is finite and inside its range: NaN, an infinity or a number too
large for float32 once it reaches the GPU never becomes a silently wrong picture. -0.0 is 0."""

from __future__ import annotations

import math
import numbers
import operator
import re
from dataclasses import dataclass

from lesson_app.errors import LessonError

# Far beyond what a classroom scene needs, and far enough inside float32's range (3e38) that
# products of a few such numbers on the GPU stay finite.
LIMIT = 1e6


def fmt(x: float) -> str:
    """A bound as a user writes it: 1e6, not 1e+06."""
    if isinstance(x, int) and not isinstance(x, bool):
        return str(x)
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


@dataclass(frozen=True)
class Number:
    """A real number (or an integer) in [lo, hi], or (lo, hi] where `open_lo`."""

    kind: str  # "float" or "int"
    lo: float
    hi: float
    open_lo: bool = False
    unit: str = ""  # said after the range: "seconds", "degrees", "m"
    nonzero: float = 0.0  # a magnitude below this is refused too (a scale of 0 flattens)

    def accepts(self, x) -> bool:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            return False
        if self.kind == "int" and not isinstance(x, int):
            return False
        if isinstance(x, float) and not math.isfinite(x):
            return False
        above = x > self.lo if self.open_lo else x >= self.lo
        return above and x <= self.hi and abs(x) >= self.nonzero

    def range_text(self) -> str:
        text = f"{'(' if self.open_lo else '['}{fmt(self.lo)}, {fmt(self.hi)}]"
        return text + (f" {self.unit}" if self.unit else "")

    def describe(self) -> str:
        what = "an integer" if self.kind == "int" else "a number"
        rest = f", and not within {fmt(self.nonzero)} of 0" if self.nonzero else ""
        return f"{what} in {self.range_text()}{rest}"

    def normal(self, x):
        """The value as used: an int, or a float with -0.0 made 0.0 (a record, a comparison or
        a file name made from it then says 0)."""
        return int(x) if self.kind == "int" else float(x) + 0.0

    def edges(self) -> tuple[list, list]:
        """(values just outside the range, values just inside it): what a test feeds."""
        if self.kind == "int":
            lo = int(self.lo) + (1 if self.open_lo else 0)
            return [lo - 1, int(self.hi) + 1], [lo, int(self.hi)]
        lo_out = self.lo if self.open_lo else math.nextafter(self.lo, -math.inf)
        lo_in = math.nextafter(self.lo, math.inf) if self.open_lo else self.lo
        outside, inside = [lo_out, math.nextafter(self.hi, math.inf)], [lo_in, self.hi]
        if self.nonzero:
            below = math.nextafter(self.nonzero, 0.0)
            outside += [below, -below]
            inside += [self.nonzero, -self.nonzero]
        return outside, inside


# --- the command line ------------------------------------------------------------------------------

_INTEGER = re.compile(r"\s*[+-]?[0-9]+\s*")
_PAIR = re.compile(r"\s*([0-9]+)\s*[xX]\s*([0-9]+)\s*")


@dataclass(frozen=True)
class Option:
    """A numeric option: `parse` is its argparse type, so that a bad value is one line naming
    the flag before any work starts."""

    flag: str
    number: Number
    help: str
    pair: bool = False  # WIDTHxHEIGHT: two integers, each in the range

    def parse(self, text: str):
        if self.pair:
            w, h = self.pair_values(text)
            return f"{w}x{h}"  # what the commands read (the walkthrough, bench's record) is text
        value = self._number(text)
        if not self.number.accepts(value):
            raise LessonError(f"{self.flag} {text}: must be {self.number.describe()}")
        return self.number.normal(value)

    def _number(self, text: str):
        if self.number.kind == "int":
            try:
                return int(text) if _INTEGER.fullmatch(text) else None
            except ValueError:  # more digits than Python converts (4300): beyond every range
                return None
        try:
            return float(text)
        except ValueError:
            return None

    def pair_values(self, value) -> tuple[int, int]:
        """(width, height) from "WxH" text, or from a pair a caller passes in code."""
        if isinstance(value, str):
            match = _PAIR.fullmatch(value)
            if not match:
                raise LessonError(f"{self.flag} {value}: expected WIDTHxHEIGHT, for example 960x540")
            try:
                w, h = int(match[1]), int(match[2])
            except ValueError:  # more digits than Python converts: beyond every range
                raise LessonError(f"{self.flag} {value[:40]}...: width and height must be in "
                                  f"{self.number.range_text()}") from None
        else:  # numpy's integers too; a float or a third number is no size
            try:
                w, h = (operator.index(v) for v in value)
            except (TypeError, ValueError):
                raise LessonError(f"{self.flag} {value!r}: expected (width, height), two integers") from None
        if not (self.number.accepts(w) and self.number.accepts(h)):
            shown = value if isinstance(value, str) else f"{w}x{h}"
            raise LessonError(f"{self.flag} {shown}: width and height must be in "
                              f"{self.number.range_text()}")
        return int(w), int(h)

    def check(self, value):
        """A value given in code (a caller of Job.make): the same rule as the text."""
        if self.pair:
            return self.pair_values(value)
        if isinstance(value, numbers.Real) and not isinstance(value, (bool, int)):
            value = float(value)  # numpy's floats too
        elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
            value = int(value)
        if not self.number.accepts(value):
            raise LessonError(f"{self.flag} {value!r}: must be {self.number.describe()}")
        return self.number.normal(value)


SIZE = Option("--size", Number("int", 1, 8192), "picture size in pixels, WIDTHxHEIGHT", pair=True)
# Animation is a pure function of time; within 1e6 s (11.6 days) float64's phase of every
# animation is exact to 1e-9 s, and 1/30 s apart frames stay 1/30 s apart.
TIME = Option("--time", Number("float", -LIMIT, LIMIT, unit="seconds"), "animation time")
SPLIT = Option("--split", Number("float", 0.0, 1.0), "with --compare: where A ends, a share of the width")
FRAMES = Option("--frames", Number("int", 1, 10000), "consecutive frames, 1/30 s apart")
SAMPLES = Option("--samples", Number("int", 1, 65536), "rays per pixel and light")
THRESHOLD = Option("--threshold", Number("float", 0.0, 1.0, open_lo=True),
                   "the split's t: a rectangle grows while its next strip brings more than t of its energy")
# window/layout.py's UI_SCALES span it (not imported: parsing stays free of glfw).
UI_SCALE = Option("--ui-scale", Number("float", 0.75, 3.0), "the panel's text and width, times 13 px")
# skies.MAX_SIZE (not imported: parsing the command line stays free of numpy).
FACE_SIZE = Option("--size", Number("int", 1, 1024), "face size of a built-in map in texels")
# clip.py's MAX_FRAMES (not imported: parsing stays free of numpy).
CLIP_FRAMES = Option("--frames", Number("int", 2, 600), "frames of a clip's FROM:TO sweep")
FPS = Option("--fps", Number("float", 1.0, 60.0), "a clip's frames a second")

# Every numeric option of every command. `--set` takes knob values, whose ranges are declared
# in the step files (knobs.py); the other options name files, steps, scenes or maps (TEXT).
COMMANDS: dict[str, tuple[Option, ...]] = {
    "render": (SIZE, TIME, SPLIT, FRAMES),
    "reference": (SIZE, TIME, SAMPLES),
    "window": (SIZE, TIME, UI_SCALE),
    "walkthrough": (SIZE, TIME),
    "split-env": (THRESHOLD, FACE_SIZE),
    "bench": (SIZE,),
    "figures": (),
    "accuracy": (SIZE, TIME, SAMPLES),
    "steps": (),
    "clip": (SIZE, TIME, CLIP_FRAMES, FPS),
    "notebooks": (),
}
KNOB_VALUES = "--set"
TEXT = ("--out", "--exr", "--scene", "--env", "--step", "--compare", "--preset", "--png",
        "--against-reference", "--json", "--splitter", "--scenes", "--steps", "--write-bounds",
        "--only", "--write-readme", "--sweep", "DIR")  # DIR: notebooks' folder (positional)


def option(command: str, flag: str) -> Option:
    return next(o for o in COMMANDS[command] if o.flag == flag)


# --- the scene format ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Field:
    """A numeric key of a scene table: its range and how many numbers it holds (1; 2 or 3 as a
    list; "1|3" a number or a list of 3)."""

    number: Number
    count: int | str = 1
    help: str = ""
    nonzero_vector: bool = False  # a direction or an axis: not of length (almost) 0


_ANY = Number("float", -LIMIT, LIMIT)
_METRES = Number("float", -LIMIT, LIMIT, unit="m")
_RADIANCE = Number("float", 0.0, LIMIT)  # light and colour: never negative
_EXTENT = Number("float", 0.0, LIMIT, open_lo=True, unit="m")  # a primitive thinner than 0 has no faces

SCENE: dict[str, dict[str, Field]] = {
    "top": {
        "background": Field(_RADIANCE, 3, "linear RGB behind the scene"),
        "ambient": Field(_RADIANCE, 1, "unshadowed ambient term, times albedo"),
    },
    "camera": {
        "position": Field(_METRES, 3, "the eye"),
        "target": Field(_METRES, 3, "the point looked at"),
        "up": Field(_ANY, 3, "the picture's up (not along the line of sight)"),
        "fov": Field(Number("float", 1.0, 170.0, unit="degrees"), 1, "vertical field of view"),
    },
    "objects": {
        "position": Field(_METRES, 3, "translation"),
        "rotation": Field(Number("float", -LIMIT, LIMIT, unit="degrees"), 3, "about x, y, z"),
        "scale": Field(Number("float", -LIMIT, LIMIT, nonzero=1e-9), "1|3", "uniform or per axis"),
        "albedo": Field(Number("float", 0.0, 1.0), 3, "diffuse reflectance"),
        "size": Field(_EXTENT, 2, "plane: x, z extent"),
        "extents": Field(_EXTENT, 3, "box"),
        "radius": Field(_EXTENT, 1, "sphere, cylinder, capsule"),
        "height": Field(_EXTENT, 1, "cylinder, capsule"),
        "major_radius": Field(_EXTENT, 1, "torus"),
        "minor_radius": Field(_EXTENT, 1, "torus"),
    },
    "animation": {
        "axis": Field(_ANY, 3, "spin or bob axis", nonzero_vector=True),
        "speed": Field(Number("float", -LIMIT, LIMIT, unit="degrees/s"), 1, "spin"),
        "amplitude": Field(_METRES, 1, "bob"),
        "frequency": Field(Number("float", -LIMIT, LIMIT, unit="Hz"), 1, "bob, dance"),
    },
    "lights": {
        "color": Field(_RADIANCE, 3, "linear RGB"),
        "intensity": Field(_RADIANCE, 1, "radiance (rect), intensity, or the environment map's scale"),
        "direction": Field(_ANY, 3, "the way the light travels", nonzero_vector=True),
        "position": Field(_METRES, 3, "spot, point, rect"),
        "target": Field(_METRES, 3, "instead of direction"),
        "up": Field(_ANY, 3, "rect: turns it about its axis"),
        "cone": Field(Number("float", 1.0, 160.0, unit="degrees"), 1, "spot: full cone angle"),
        "width": Field(Number("float", 0.0, LIMIT, unit="m"), 1, "rect light size"),
        "height": Field(Number("float", 0.0, LIMIT, unit="m"), 1, "rect light size"),
        "angle": Field(Number("float", 0.0, 90.0, unit="degrees"), 1,
                       "directional: angular diameter (0: hard shadows)"),
    },
}


# --- the tables of docs/robustness.md --------------------------------------------------------------

def markdown() -> str:
    """The two tables of docs/robustness.md's "Every number" section, made from the declarations
    above (tests/test_inputs.py holds the page to them)."""
    rows = ["| option | commands | accepts | what it is |", "|---|---|---|---|"]
    options: dict[int, tuple[Option, list[str]]] = {}
    for command, declared in COMMANDS.items():
        for o in declared:
            options.setdefault(id(o), (o, []))[1].append(command)
    for o, commands in options.values():
        accepts = (f"WIDTHxHEIGHT, integers in {o.number.range_text()}" if o.pair
                   else o.number.describe())
        rows.append(f"| `{o.flag}` | {', '.join(commands)} | {accepts} | {o.help} |")
    rows.append(f"| `{KNOB_VALUES}` | render, reference, window | each knob's type and range, as its "
                "step file declares it (the README's table of knobs) | a knob's value |")
    rows += ["", "| table | key | numbers | each in | what it is |", "|---|---|---|---|---|"]
    names = {"top": "(top level)", "camera": "`[camera]`", "objects": "`[[objects]]`",
             "animation": "`animation`", "lights": "`[[lights]]`"}
    for group, fields in SCENE.items():
        for key, f in fields.items():
            count = {1: "1", 2: "2", 3: "3", "1|3": "1 or 3"}[f.count]
            rule = f.number.range_text() + (f", not within {fmt(f.number.nonzero)} of 0" if f.number.nonzero else "")
            rule += ", not all 0" if f.nonzero_vector else ""
            rows.append(f"| {names[group]} | `{key}` | {count} | {rule} | {f.help} |")
    return "\n".join(rows)
