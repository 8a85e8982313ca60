"""Progress on long commands (the clip, the figures, the accuracy table): a tqdm bar on a
terminal, with what is being made; where stderr is not a terminal (a log, CI), one line an item
instead of a bar's carriage returns."""

from __future__ import annotations

import sys


class Progress:
    def __init__(self, total: int, desc: str, lines: bool = True):
        # lines=False: no line an item off a terminal (the command prints its own, through write).
        self.total, self.desc, self.done, self.lines = total, desc, 0, lines
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="", file=sys.stderr, leave=False)

    def step(self, text: str) -> None:
        """One item done: `text` says which."""
        self.done += 1
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)
        elif self.lines:
            print(f"{self.desc}: {self.done}/{self.total}: {text}", file=sys.stderr, flush=True)

    def write(self, line: str) -> None:
        """A line of the command's own output (stdout), printed above the bar."""
        if self.bar is not None:
            self.bar.write(line, file=sys.stdout)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
