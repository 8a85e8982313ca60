"""The classroom window (`lesson-app window`, or `lesson-app` alone): glfw and Dear ImGui around
the same Renderer the headless path uses.

    app.py        composes the parts below; the loop: events, files, render, present, panel, swap
    display.py    the glfw window, its OpenGL core context (4.3, else 4.1, else 3.3), its title
    session.py    what is chosen: steps, knob values, split view, clock
    sides.py      the renderers on screen (left, and right in the split view) and their last frames
    events.py     what each key does; the knobs' own shortcuts; the glfw callbacks that act on them
    scheduler.py  when to draw and at what level; when input makes a frame in progress stale
    preview.py    previews while the view moves: the resolution and lights that keep 10 frames/s
    reload.py     shader and step files edited while the window runs: recompiled, read again
    watch.py      shader and step files polled for edits
    capture.py    F12: the view (Shift: the whole window) as a PNG
    layout.py     the view beside the panel; the panel's scale
    camera.py     mouse orbit and zoom
    panel.py      the Dear ImGui panel; the short confirmation over the view
    present.py    the colour target to the screen through the sRGB curve; the split view
    timings.py    smoothed ms per pass
    responsiveness.py, screenshot.py  measuring the window; the README's picture of it
"""
