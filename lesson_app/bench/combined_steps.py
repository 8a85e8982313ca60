"""The environment step with another soft shadow: the combinations a user would try, written as
a user would write them, a step file that extends the soft-shadow step and the split's step
(lesson_app/steps.step_from_text parses it as one of steps/). Every light of the split then
casts PCSS's shadow, or moment soft shadows', instead of step 4's; at the same map size as step 6,
with each method's own defaults, and without step 6's light budget (a knob of step 6's own)."""

from __future__ import annotations

from functools import lru_cache

COMBINATIONS = {
    "env_pcss": '''
id = "env_pcss"
title = "Environment lighting, PCSS"
slide = "after 2.6"
notice = "Every light of the split with PCSS's soft shadow (step 11) instead of step 4's."
extends = ["pcss", "env_split"]
passes = ["gbuffer", "split", "depth", "visibility", "compose"]
[program]
vert = "common/fullscreen.vert"
frag = "11_pcss/visibility.frag"
[defaults]
shadow_map_size = 256
show_split = false
''',
    "env_moment_soft": '''
id = "env_moment_soft"
title = "Environment lighting, moment soft shadows"
slide = "after 2.6"
notice = "Every light of the split with moment soft shadows (step 12) instead of step 4's."
extends = ["moment_soft", "env_split"]
passes = ["gbuffer", "split", "depth", "basis", "filter", "visibility", "compose"]
[program]
vert = "common/fullscreen.vert"
frag = "12_moment_soft/visibility.frag"
basis = "12_moment_soft/basis.frag"
[defaults]
shadow_map_size = 256
show_split = false
''',
}


@lru_cache(maxsize=None)
def combined_step(step_id: str):
    from lesson_app.steps import step_from_text

    return step_from_text(f"90_{step_id}.toml", COMBINATIONS[step_id])
