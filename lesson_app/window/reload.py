"""Files edited while the window runs: shaders recompiled (R, or an edit the watcher sees), step
files read again. Neither ever closes the window: what does not compile or load keeps the last
good programs and steps on screen, its error in the red banner (and the title) until an edit
loads."""

from __future__ import annotations

from pathlib import Path

from lesson_app import resources
from lesson_app.errors import LessonError
from lesson_app.gpu.shaders import ShaderError
from lesson_app.steps import read_steps
from lesson_app.window.watch import FolderWatcher, ShaderWatcher

STEP_FILES = "[0-9][0-9]_*.toml"


class Reloader:
    def __init__(self, steps_folder: Path, note, interval: float = 0.5):
        self.steps_folder = Path(steps_folder)
        self.note = note  # says what a reload did
        self.shader_watcher = ShaderWatcher(interval)
        self.step_watcher = FolderWatcher(self.steps_folder, STEP_FILES, interval)
        self.shader_error = None  # a program that does not compile, until a reload compiles
        self.step_error = None  # a step file edited into one that does not load
        self.asked = False  # R, or an edit seen while idle: recompile at the next frame, and say so
        self.steps_changed = False  # a step file changed, seen while idle

    @property
    def banner(self) -> str | None:
        """What the red banner over the view says: a shader or a step file that does not load."""
        return self.shader_error or self.step_error

    def failed(self, error: ShaderError) -> None:
        self.shader_error = str(error)

    def changed_while_idle(self, renderers) -> bool:
        """Whether a watched file changed; what changed is left for the next frame to act on."""
        if self.step_watcher.changed():
            self.steps_changed = True
            return True
        if self.shader_watcher.changed(shader_files(renderers)):
            self.asked = True
            return True
        return False

    def steps_due(self) -> bool:
        due, self.steps_changed = self.steps_changed or self.step_watcher.changed(), False
        return due

    def shaders_due(self, renderers) -> bool:
        return self.asked or self.shader_watcher.changed(shader_files(renderers))

    def reload_steps(self, session, sides) -> bool:
        """The step files read again (an edit saved): the steps on screen take their new
        notice, knobs and program. A folder that no longer loads keeps the last good steps,
        its one-line error in the banner until an edit loads. True where the steps changed."""
        s = session
        before = s.steps, dict(s.knobs), (s.index, s.right_index, s.focus)
        try:
            s.replace_steps(read_steps(self.steps_folder))
            _set_steps(s, sides)
        except (LessonError, ShaderError) as e:
            s.steps, s.knobs = before[0], before[1]
            s.index, s.right_index, s.focus = before[2]
            _set_steps(s, sides)
            self.step_error = " ".join(str(e).split())
            return False
        self.step_error = None
        self.note.show(f"steps reloaded from {resources.display_path(self.steps_folder)}")
        return True

    def reload_shaders(self, renderers) -> None:
        """Recompile from the files. On an error each renderer keeps its last good programs
        and the panel shows the error until a reload compiles."""
        asked, self.asked = self.asked, False
        try:
            for r in renderers:
                r.reload_shaders()
            self.shader_error = None
            note = f"shaders reloaded ({len(shader_files(renderers))} files)"
        except ShaderError as e:
            self.shader_error = str(e)
            note = "shaders reloaded: one does not compile (see the banner)"
        if asked:  # R says it did something; an edit picked up shows in the picture itself
            self.note.show(note)


def shader_files(renderers) -> set:
    return set().union(*(r.shader_files() for r in renderers))


def _set_steps(session, sides) -> None:
    """Each side's renderer on the session's step for it (`sides`: the left and right
    renderers, the right None until the split view first opens)."""
    left, right = sides
    for r, step in ((left, session.step), (right, session.right_step)):
        if r is not None:
            r.set_step(step, session.knobs_of(step))
