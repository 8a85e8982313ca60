"""Knobs: each is declared once, in a step's TOML, and everything else reads that declaration:
the CLI's `--set name=value`, validation, the shader uniform `u_<name>`, the window's widget and
the benchmark's sweep axis (docs/adding_a_step.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from lesson_app.errors import LessonError, near_miss

TYPES = ("int", "float", "bool", "enum")
_FIELDS = {"name", "type", "default", "min", "max", "choices", "odd", "pow2", "log", "key",
           "help", "uniform", "label"}


@dataclass(frozen=True)
class Knob:
    name: str
    type: str
    default: object
    help: str
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] = ()
    odd: bool = False  # int knobs that must be odd (a kernel with a centre texel)
    pow2: bool = False  # int knobs that must be a power of two (texture sizes)
    log: bool = False  # sample and show on a log scale
    key: str = ""  # the window's shortcut, if any
    uniform: bool = True  # set as `u_<name>` on the step's programs
    label: str = ""
    # An enum's choices as first declared: what the shader's values count in, so that a step
    # narrowing the choices (step 4's `filter`: sat, mip) does not renumber them.
    declared: tuple[str, ...] = ()

    @staticmethod
    def from_toml(table: dict, where: str) -> "Knob":
        unknown = set(table) - _FIELDS
        if unknown:
            bad = sorted(unknown)[0]
            raise LessonError(f"{where}: unknown knob field '{bad}'{near_miss(bad, _FIELDS)}")
        for required in ("name", "type", "default", "help"):
            if required not in table:
                raise LessonError(f"{where}: knob {table.get('name', '?')!r} lacks '{required}'")
        if table["type"] not in TYPES:
            raise LessonError(f"{where}: knob '{table['name']}' has type '{table['type']}', "
                              f"expected one of {', '.join(TYPES)}")
        knob = Knob(**{k: (tuple(v) if k == "choices" else v) for k, v in table.items()})
        object.__setattr__(knob, "declared", knob.choices)
        if knob.type == "enum" and not knob.choices:
            raise LessonError(f"{where}: enum knob '{knob.name}' lists no choices")
        # The declared default must itself be valid: a typo in a step file fails at load time.
        object.__setattr__(knob, "default", knob.parse(knob.default, f"{where}: default of"))
        return knob

    # -- validation -----------------------------------------------------------------------------
    def parse(self, value, where: str = "--set") -> object:
        """Convert a TOML value or a command-line string to this knob's type, or raise a
        LessonError that says what the knob accepts."""
        text = value if isinstance(value, str) else None
        try:
            if self.type == "bool":
                if isinstance(value, bool):
                    v = value
                elif text is not None and text.lower() in ("1", "true", "on", "yes"):
                    v = True
                elif text is not None and text.lower() in ("0", "false", "off", "no"):
                    v = False
                else:
                    raise ValueError
            elif self.type == "enum":
                v = str(value)
                if v not in self.choices:
                    raise LessonError(f"{where} {self.name}={value}: choose one of "
                                      f"{', '.join(self.choices)}{near_miss(v, self.choices)}")
            elif self.type == "int":
                if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                    raise ValueError
                v = int(value) if not isinstance(value, str) else int(value.strip(), 10)
            else:
                if isinstance(value, bool):
                    raise ValueError
                v = float(value) + 0.0  # -0.0 is 0: the same value, shown and recorded alike
                if not math.isfinite(v):
                    raise ValueError
        except (ValueError, TypeError):
            raise LessonError(f"{where} {self.name}={value}: {self.describe()}") from None
        if self.type in ("int", "float"):
            if (self.min is not None and v < self.min) or (self.max is not None and v > self.max):
                raise LessonError(f"{where} {self.name}={value}: out of range, {self.describe()}")
            if self.odd and v % 2 == 0:
                raise LessonError(f"{where} {self.name}={value}: must be odd, {self.describe()}")
            if self.pow2 and (v & (v - 1)) != 0:
                raise LessonError(f"{where} {self.name}={value}: must be a power of two, "
                                  f"{self.describe()}")
        return v

    def describe(self) -> str:
        if self.type == "enum":
            return "one of " + ", ".join(self.choices)
        if self.type == "bool":
            return "true or false"
        rules = [f"{self.type} in [{_fmt(self.min)}, {_fmt(self.max)}]"]
        if self.odd:
            rules.append("odd")
        if self.pow2:
            rules.append("a power of two")
        return ", ".join(rules)

    # -- uses of the declaration ----------------------------------------------------------------
    def uniform_value(self, value) -> float | int:
        """What the shader's `u_<name>` receives: enums as their index among the choices first
        declared (the shader compares it with `<NAME>_<CHOICE>`, see defines()), bools as 0/1."""
        if self.type == "enum":
            return self.declared.index(value)
        if self.type == "bool":
            return int(value)
        return value

    def defines(self) -> dict[str, int]:
        """An enum's choices as GLSL names with stable values: `filter` gives FILTER_BLUR 0,
        FILTER_SAT 1, FILTER_MIP 2 to every program of a step that has the knob."""
        if self.type != "enum":
            return {}
        return {f"{self.name.upper()}_{c.upper()}": i for i, c in enumerate(self.declared)}

    def samples(self, count: int, lo=None, hi=None) -> list:
        """Points along this knob's declared range (or from lo to hi, either way round), for a
        benchmark sweep or a clip: every choice of an enum; for numbers `count` points, geometric
        where the knob is `log`, snapped to what the knob accepts (odd, power of two), each once."""
        if self.type == "enum":
            return list(self.choices)
        if self.type == "bool":
            return [False, True]
        lo = self.min if lo is None else lo
        hi = self.max if hi is None else hi
        if count <= 1:
            return [self.default]
        if self.log and lo > 0 and hi > 0:
            raw = [lo * (hi / lo) ** (i / (count - 1)) for i in range(count)]
        else:
            raw = [lo + (hi - lo) * i / (count - 1) for i in range(count)]
        bottom, top = min(lo, hi), max(lo, hi)
        out = []
        for x in raw:
            if self.type == "int":
                x = int(round(x))
                if self.pow2:
                    x = 2 ** int(round(math.log2(max(x, 1))))
                if self.odd and x % 2 == 0:
                    x = x + 1 if x + 1 <= top else x - 1
                x = min(max(x, int(bottom)), int(top))
            if x not in out:
                out.append(x)
        return out

    def with_default(self, value) -> "Knob":
        return replace(self, default=self.parse(value, "default of"))


def _fmt(x) -> str:
    return "-inf" if x is None else (f"{x:g}" if isinstance(x, float) else str(x))


@dataclass
class KnobValues:
    """The current value of each knob of a step; assignment goes through validation."""

    knobs: dict[str, Knob]
    values: dict[str, object] = field(default_factory=dict)

    def __post_init__(self):
        for name, knob in self.knobs.items():
            self.values.setdefault(name, knob.default)

    def __getitem__(self, name: str):
        return self.values[name]

    def set(self, name: str, value, where: str = "--set") -> None:
        if name not in self.knobs:
            raise LessonError(f"{where} {name}=...: this step has no knob '{name}'"
                              f"{near_miss(name, self.knobs)}; it has {', '.join(self.knobs)}")
        self.values[name] = self.knobs[name].parse(value, where)

    def set_from_cli(self, assignments: list[str]) -> None:
        for item in assignments:
            if "=" not in item:
                raise LessonError(f"--set {item}: expected name=value")
            name, value = item.split("=", 1)
            self.set(name.strip(), value.strip())

    def uniforms(self) -> dict[str, float | int]:
        return {f"u_{n}": k.uniform_value(self.values[n]) for n, k in self.knobs.items() if k.uniform}

    def copy(self) -> "KnobValues":
        return KnobValues(self.knobs, dict(self.values))

    def view(self, overrides: dict) -> "KnobValues":
        """The same knobs with some values replaced, unvalidated: one light's own settings
        (lights/budget.py), which the passes read as they read the step's."""
        return KnobValues(self.knobs, {**self.values, **overrides})
