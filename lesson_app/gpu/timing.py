"""Time per pass.

On a real GPU: GL timer queries (`ctx.query(time=True)`), which measure the GPU's own work.
On llvmpipe (Mesa's CPU rasteriser) those queries under-report 10 to 30 times (measured: 0.13 ms
reported for a PCF pass whose wall time around `ctx.finish()` is 3.6 ms), so there each pass is
timed by the wall clock around `ctx.finish()`. Every report says which clock it used."""

from __future__ import annotations

import time
from contextlib import contextmanager


def choose_clock(requested: str, software: bool) -> str:
    if requested == "auto":
        return "wall_finish" if software else "gl_timer_query"
    if requested in ("query", "gl_timer_query"):
        return "gl_timer_query"
    if requested in ("wall", "wall_finish"):
        return "wall_finish"
    raise ValueError(f"unknown clock {requested!r}")


class Timer:
    def __init__(self, ctx, clock: str):
        self.ctx = ctx
        self.clock = clock
        self._queries = {}

    @contextmanager
    def measure(self, name: str, into: dict):
        """Time the GL work issued inside the block; store ms in `into[name]`."""
        if self.clock == "gl_timer_query":
            query = self._queries.get(name) or self._queries.setdefault(name, self.ctx.query(time=True))
            with query:
                yield
            into[name] = query.elapsed / 1e6  # reading waits for the result
        else:
            self.ctx.finish()  # nothing earlier may be charged to this pass
            t0 = time.perf_counter()
            yield
            self.ctx.finish()
            into[name] = (time.perf_counter() - t0) * 1e3
