import os
import tempfile

import numpy as np
import pytest

# The splits' disk cache (lesson_app/lights/environment/split_store.py) in a folder of this run's own, before
# anything is imported or launched: a test sees its first split computed, and no run writes to
# the user's cache (the commands the tests launch inherit it).
os.environ["LESSON_APP_CACHE"] = tempfile.mkdtemp(prefix="lesson_app_cache_")

from lesson_app import headless  # noqa: E402


@pytest.fixture
def gpu():
    """The shared headless context; after the test, no GL error may be pending."""
    g = headless.shared_gpu()
    g.ctx.error  # clear anything a previous test left, so the check below is this test's own
    yield g
    assert g.ctx.error == "GL_NO_ERROR"


@pytest.fixture(scope="session")
def quick_accuracy(tmp_path_factory):
    """One `lesson-app accuracy --quick` run of the whole table, shared by the tests of its
    bounds (test_accuracy.py) and of its targets (test_accuracy_targets.py): (folder, results)."""
    import json
    import time

    from lesson_app import cli

    out = tmp_path_factory.mktemp("accuracy")
    start = time.perf_counter()
    assert cli.main(["accuracy", "--quick", "--out", str(out)]) == 0
    print(f"accuracy --quick: {time.perf_counter() - start:.1f} s")
    return out, json.loads((out / "results.json").read_text())


def read_texture(tex, components=1) -> np.ndarray:
    """A float texture as (h, w) or (h, w, c), row 0 at v = 0 (GL's order); a texture array
    as (layers, h, w, c), or its one layer as (h, w, c)."""
    w, h, *layers = tex.size
    arr = np.frombuffer(tex.read(), dtype="f4").reshape(*layers, h, w, tex.components)
    if layers and layers[0] == 1:
        arr = arr[0]
    return arr[..., 0] if components == 1 else arr
