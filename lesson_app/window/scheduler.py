"""When the window draws, and at what level: a preview while the camera or a knob moves or the
animation plays, the full picture once the view has been still for `quiet` seconds, nothing at
all while the pictures on screen are the full ones of what is asked (a still view waits for
input instead). It also says when a frame in progress has gone stale and should stop, and
whether the frames that follow an input have settled on screen.

No window or GL here: the app tells it what happened (input, a frame begun, a frame done)."""

from __future__ import annotations

import time

from lesson_app.window.preview import DIVISORS, FULL, PLAYING_DIVISOR, QUIET_S, Preview

SETTLE_FRAMES = 3  # frames presented after the last input before a still view stops drawing


class Scheduler:
    def __init__(self, session, camera, quiet: float = QUIET_S, now=time.perf_counter):
        self.session, self.camera = session, camera
        self.preview = Preview()
        self.quiet = quiet  # seconds without a change before the full picture
        self.now = now
        self.level = FULL  # what the pictures on screen were rendered at
        self.rendering = FULL  # what the frame in progress renders at
        self.moved_at = -float("inf")  # when the camera or a knob last changed
        self.changed = False  # input since the frame in progress began that changes the picture
        self.urgent = False  # a key since the frame in progress began: a preview stops too
        self.drawn = None  # what the pictures on screen were rendered from
        # Input seen (every callback counts it), and as much of it as the last presented frame
        # had: a still view with nothing new is not drawn again (the panel and present would
        # cost a third of a core four times a second, a laptop's battery in a lecture).
        self.inputs, self.presented = 0, -1
        self.settle = 0  # frames still to present after input: imgui settles over a few

    # -- what happened ----------------------------------------------------------------------------
    def saw_input(self) -> None:
        self.inputs += 1

    def moved(self) -> None:
        """The camera or a knob changed: previews until the view is still again."""
        self.changed, self.moved_at = True, self.now()

    def keyed(self) -> None:
        """A key that changes the picture: a frame in progress is for the old state, and stops."""
        self.changed = self.urgent = True

    def begin(self, level) -> None:
        """A frame at `level` starts: input from now on is new to it."""
        self.changed = self.urgent = False
        self.rendering = level

    def finished(self, state, done: bool) -> None:
        """The frame of `state` ended, complete or stopped. Input during its last pass (after
        the renderer's last question) may have changed what this picture should be: then it is
        drawn again next turn."""
        self.drawn = state if done and not self.changed else None
        if done:
            self.level = self.rendering

    def presented_frame(self) -> None:
        self.settle = SETTLE_FRAMES if self.inputs != self.presented else max(self.settle - 1, 0)
        self.presented = self.inputs

    # -- what to draw -----------------------------------------------------------------------------
    @property
    def moving(self) -> bool:
        """The camera or a knob changed in the last `quiet` seconds."""
        return self.now() - self.moved_at < self.quiet

    @property
    def interacting(self) -> bool:
        """The picture is changing: the animation plays, or the camera or a knob moves."""
        return not self.session.clock.paused or self.moving

    def choose(self):
        """The resolution and lights to render at: a preview while interacting, else full;
        while only the animation plays, a preview no coarser than PLAYING_DIVISOR."""
        if not self.interacting:
            return FULL
        shown = [st.id for st in self.session.shown()]
        return self.preview.choose(shown, DIVISORS[-1] if self.moving else PLAYING_DIVISOR)

    def state(self, t: float, size, level=FULL):
        """What the pictures are rendered from; the same again means the same pictures."""
        s = self.session
        return (tuple((st.id, tuple(s.knobs_of(st).values.items())) for st in s.shown()), t,
                tuple(self.camera.position), size, s.split, level)

    def still(self, size) -> bool:
        """Paused, and the pictures on screen are the full ones of the current state."""
        return self.session.clock.paused and self.drawn == self.state(self.session.clock.time(), size)

    def stopping(self, size) -> bool:
        """Paused, a preview on screen, and the view just stopped moving: until `quiet` has
        passed the next frame would be the same preview, so the loop waits for input."""
        clock = self.session.clock
        return clock.paused and self.drawn == self.state(clock.time(), size, self.choose())

    def quiet_left(self) -> float:
        return max(self.quiet - (self.now() - self.moved_at), 0.0)

    @property
    def settled(self) -> bool:
        """No input since the last presented frame, nor in the few before it."""
        return self.inputs == self.presented and self.settle == 0

    @property
    def stale(self) -> bool:
        """Whether input has made the frame in progress stale. A preview stops for a key only:
        while the camera or a knob moves it runs to its end (each one is short) and the next
        starts from where they are then."""
        return self.urgent if not self.rendering.full else self.changed
