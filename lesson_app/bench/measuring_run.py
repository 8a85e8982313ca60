"""What every measuring command (the bench's comparison groups, the accuracy tool) does around
its own measuring, in one place: the output folder checked and the QUICK or FULL configuration
picked (with --size over it) before anything runs; the shared GPU and the machine's description
once every job is built and checked (bad input costs no rendering); the command line that made
the files, for their provenance line; the files written, and where they went printed."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from lesson_app import headless
from lesson_app.job import parse_size
from lesson_app.bench.report import check_folder, machine, write_files
from lesson_app.resources import display_path

# The options whose value, left at its default, the command line of the provenance omits.
DEFAULTS = {"quick": False, "scene": "default", "env": "studio", "size": None}


class MeasuringRun:
    """One run of a command: its folder, its configuration and, from `open_gpu()` on, the GPU
    and the machine's description. The clock starts when the run does."""

    def __init__(self, args, quick, full):
        """`quick` and `full`: the command's two configurations (dataclasses with a `size`)."""
        self.started = time.perf_counter()
        self.args = args
        self.folder = check_folder(args.out)
        config = quick if args.quick else full
        self.config = dataclasses.replace(config, size=parse_size(args.size)) if args.size else config
        self.gpu = None
        self.machine = None

    def open_gpu(self):
        """The shared GPU, and the machine's description (the date and load the run began with);
        called once every job is checked, so that bad input opens no context."""
        self.gpu = headless.shared_gpu()
        self.machine = machine(self.gpu)
        return self.gpu

    def seconds(self) -> float:
        return round(time.perf_counter() - self.started, 1)

    def command(self, words: str, *options: str) -> str:
        """The command line that makes these files: `words`, then each of `options` (in the
        order given) where its value is not the default, then --out."""
        text = words
        for name in options:
            value = getattr(self.args, name)
            if value != DEFAULTS[name]:
                text += f" --{name}" if value is True else f" --{name} {value}"
        return text + f" --out {self.args.out}"

    def write(self, files: dict) -> None:
        """The text files, each written atomically (bench/report.write_files), the folder made
        only now."""
        write_files(self.folder, files)

    def say_written(self, names: list, seconds: float) -> None:
        """The line that says which files went where, and how long the run took."""
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + f" and {names[-1]}"
        print(f"wrote {listed} to {display_path(Path(self.folder))} ({seconds:.0f} s)")
