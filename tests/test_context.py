import moderngl
import pytest

from lesson_app.errors import LessonError
from lesson_app.gpu import context


@pytest.mark.parametrize("platform, backend, kwargs, remedy", [
    ("linux", "EGL", {"backend": "egl"}, "apt-get install"),
    ("darwin", "CGL", {}, "macOS provides OpenGL 4.1"),
    ("win32", "WGL", {}, "update the graphics driver"),
    ("freebsd14", "EGL", {"backend": "egl"}, "apt-get install"),
])
def test_each_desktop_gets_its_own_headless_context(monkeypatch, platform, backend, kwargs, remedy):
    """EGL on Linux, moderngl's default (CGL, WGL) on macOS and Windows: the arguments each
    platform's branch passes, and, when its context cannot be made, one line naming the
    backend, the loader's words and what to do."""
    asked = []

    def fail(**given):
        asked.append(given)
        raise Exception("no context here (0x3001)\nsecond line")

    monkeypatch.setattr(moderngl, "create_context", fail)
    with pytest.raises(LessonError) as e:
        context.headless(platform=platform)
    msg = str(e.value)
    assert asked == [{"standalone": True, "require": context.GL_FLOOR, **kwargs}]
    assert "\n" not in msg
    assert f"through {backend}" in msg and "3.3" in msg and "no context here (0x3001)" in msg and remedy in msg


def test_this_machine_s_branch_is_the_one_every_test_runs_on(gpu):
    """The shared context of every other test came through headless() on this platform."""
    import sys

    _, name, _ = context.headless_backend(sys.platform)
    assert name == ("EGL" if sys.platform.startswith("linux") else "CGL" if sys.platform == "darwin" else "WGL")
    assert gpu.ctx.version_code >= context.GL_FLOOR


def test_fragment_path_is_forceable(gpu):
    forced = context.wrap(gpu.ctx, no_compute=True)
    assert forced.compute is False
    assert context.wrap(gpu.ctx).compute == (gpu.ctx.version_code >= 430)


def test_timing_clock_is_wall_on_llvmpipe(gpu):
    if gpu.software:
        assert gpu.timer.clock == "wall_finish"
    else:
        assert gpu.timer.clock == "gl_timer_query"


def test_the_pool_counts_and_keeps_its_buffers(gpu):
    """A compute pass's storage buffer is pooled as a texture is: the same one back while its size
    holds, its bytes in the count, released with the rest (and no framebuffer released with it,
    though a buffer's GL name may equal an attachment's)."""
    from lesson_app.gpu.textures import TexturePool

    pool = TexturePool(gpu.ctx)
    tex = pool.texture("t", (8, 8), 4, "f4")
    fbo = pool.framebuffer([tex])
    buf = pool.buffer("work", 4096)
    assert pool.buffer("work", 4096) is buf
    assert pool.bytes() == 8 * 8 * 16 + 4096 and pool.peak_bytes == pool.bytes()
    bigger = pool.buffer("work", 8192)
    assert bigger is not buf and bigger.size == 8192
    pool.end_frame()  # both were asked for this frame: the smaller one is kept aside
    assert pool.bytes() == 8 * 8 * 16 + 4096 + 8192
    assert pool.buffer("work", 8192) is bigger
    pool.end_frame()  # a frame that did not ask for it: released
    assert pool.bytes() == 8 * 8 * 16 + 8192
    pool.release("work")
    assert pool.bytes() == 8 * 8 * 16
    fbo.use()  # still alive
    pool.release_all()
    assert pool.bytes() == 0


def test_the_pool_allocates_a_declared_target_of_each_kind(gpu):
    """A sized Target (gpu/textures.py) comes back from the pool as it declares it: a texture
    array of its format, a depth renderbuffer, a depth texture, a buffer of its bytes; and the
    pool counts the bytes the Target says."""
    from lesson_app.gpu.textures import Target, TexturePool

    pool = TexturePool(gpu.ctx)
    try:
        basis = Target("basis", "shadow_map_size", 4, "f2", layers=3).sized((16, 16))
        tex = pool.allocate("basis[key]", basis)
        assert (tex.size, tex.components, tex.dtype) == ((16, 16, 3), 4, "f2")
        assert pool.bytes() == basis.nbytes == 16 * 16 * 3 * 4 * 2
        assert pool.allocate("basis[key]", basis) is tex  # the same one back while its spec holds
        depth = pool.allocate("d", Target("d", kind="depth").sized((8, 4)))
        assert depth.size == (8, 4) and pool.allocate("d", Target("d", kind="depth").sized((8, 4))) is depth
        atlas = pool.allocate("atlas", Target("atlas", kind="depth_texture").sized((32, 32)))
        assert atlas.depth and atlas.size == (32, 32)
        work = Target("work", components=4, dtype="u4", layers=2, kind="buffer").sized((8, 8))
        assert pool.allocate("work", work).size == work.nbytes == 8 * 8 * 2 * 16
        assert Target("half", divisor=2).sized((5, 3)).size == (3, 2)  # rounded up
        assert basis.describe() == "16x16x3 4xf2" and "depth" in Target("d", kind="depth").sized((2, 2)).describe()
    finally:
        pool.release_all()
