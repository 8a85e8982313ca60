import moderngl
import pytest

from lesson_app.errors import LessonError
from lesson_app.gpu import context


def test_no_context_says_what_to_install(monkeypatch):
    def fail(**kwargs):
        raise Exception("eglInitialize failed (0x3001)")

    monkeypatch.setattr(moderngl, "create_context", fail)
    with pytest.raises(LessonError) as e:
        context.headless()
    msg = str(e.value)
    assert "\n" not in msg
    assert "EGL" in msg and "3.3" in msg and "eglInitialize failed" in msg and "apt-get install" in msg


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
