"""lesson_app/progress.py: a bar on a terminal, a line an item elsewhere."""

import io
import sys
import time

from lesson_app.progress import Progress


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_off_a_terminal_one_line_an_item(capsys):
    with Progress(3, "figures") as p:
        for name in ("a", "b", "c"):
            p.step(name)
    err = capsys.readouterr().err.splitlines()
    assert err == ["figures: 1/3: a", "figures: 2/3: b", "figures: 3/3: c"]


def test_a_command_with_its_own_lines_adds_none(capsys):
    with Progress(2, "accuracy", lines=False) as p:
        p.write("case one")
        p.step("one")
    out = capsys.readouterr()
    assert out.out == "case one\n" and out.err == ""


def test_on_a_terminal_a_bar_with_what_is_made(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    with Progress(4, "clip") as p:
        for i in range(4):
            time.sleep(0.12)  # past tqdm's refresh interval
            p.step(f"M = {i}")
    text = tty.getvalue()
    assert "\r" in text and "clip" in text and "4/4" in text and "M = 3" in text
