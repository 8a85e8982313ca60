"""The notebooks in a real browser: JupyterLab on 127.0.0.1 and Debian's Chromium driven headless
by Playwright. Two notebooks, every cell run from the menu as a student would: the frame is a
picture, not a blank; a drag on it orbits; a control and a preset re-render; the compare view's
divider moves; the console holds no error. `.ci/run` installs Chromium (apt) and Playwright (the
test extra); on a machine without Chromium the test is skipped, in CI it fails."""

import io
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from servers import free_port, wait_for

pytest.importorskip("jupyterlab", reason="the notebook extra is not installed")

SIZE = "320x180"


def _chromium():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("Chromium is missing (apt-get install chromium): the browser test must run in CI")
        pytest.skip("Chromium is not installed (apt-get install chromium)")
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab serving a student's copy of the notebooks, with frames of SIZE."""
    root = tmp_path_factory.mktemp("lab")
    subprocess.run([sys.executable, "-m", "lesson_app", "notebooks", str(root), "--no-open"],
                   check=True, capture_output=True)
    port = free_port()
    log = open(root / "lab.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
                             "--ip=127.0.0.1", "--IdentityProvider.token=t", f"--ServerApp.root_dir={root}",
                             "--allow-root", "--LabApp.news_url=None"],
                            env={**os.environ, "LESSON_APP_NOTEBOOK_SIZE": SIZE}, stdout=log, stderr=log)
    try:
        if not wait_for(f"http://127.0.0.1:{port}/api/status?token=t", 120):
            pytest.fail("JupyterLab did not start: " + (root / "lab.log").read_text()[-2000:])
        yield f"http://127.0.0.1:{port}"
    finally:
        proc.terminate()
        proc.wait(30)
        log.close()


@pytest.fixture(scope="module")
def browser():
    executable = _chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        yield b
        b.close()


class Notebook:
    """A notebook opened in its own workspace (?reset: no tab of an earlier run starts a second
    kernel), every cell run from the Run menu, and the console's errors collected."""

    def __init__(self, browser, lab, name):
        self.page = browser.new_page(viewport={"width": 1280, "height": 1000})
        self.errors = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(f"{lab}/lab/workspaces/{Path(name).stem}/tree/{name}?reset&token=t")
        self.page.wait_for_selector(".jp-Notebook", timeout=120_000)
        self.run_all()
        self.frame = self.page.wait_for_selector("img.renderview-view", timeout=180_000)
        self.wait_idle()

    def run_all(self):
        """Run > Run All Cells, once the kernel is up (before that the menu item is disabled and
        a click does nothing), again if no cell started."""
        for _ in range(4):
            self.page.locator(".jp-StatusBar-Item", has_text="Idle").first.wait_for(timeout=120_000)
            self.page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
            self.page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
            for _ in range(40):
                prompts = self.page.locator(".jp-CodeCell .jp-InputPrompt").all_inner_texts()
                if any(p.strip() not in ("", "[ ]:") for p in prompts):
                    return
                self.page.wait_for_timeout(250)
            self.page.keyboard.press("Escape")
        pytest.fail("Run All Cells started no cell")

    def wait_idle(self):
        """Until the kernel has run every code cell (each prompt shows its number, none [*])."""
        for _ in range(720):
            prompts = self.page.locator(".jp-CodeCell .jp-InputPrompt").all_inner_texts()
            if prompts and all(re.fullmatch(r"\[\d+\]:", p.strip()) for p in prompts):
                return
            self.page.wait_for_timeout(250)
        pytest.fail(f"the kernel did not finish the cells: {prompts}")

    def picture(self) -> np.ndarray:
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(self.frame.screenshot())).convert("RGB")).astype(int)

    def changed(self, before: np.ndarray, what: str, timeout_s: float = 30.0) -> np.ndarray:
        """The picture once it differs from `before` (the kernel renders, the browser shows it)."""
        end = time.time() + timeout_s
        while time.time() < end:
            now = self.picture()
            if now.shape == before.shape and np.abs(now - before).mean() > 0.5:
                return now
            self.page.wait_for_timeout(200)
        pytest.fail(f"{what}: the frame did not change")

    def set_control(self, label: str, value: str) -> None:
        """Type a value into a control's readout, as a student does."""
        control = self.page.locator(".widget-slider", has_text=label).first
        readout = control.locator(".widget-readout")
        readout.click()
        readout.press("Control+A")
        readout.type(value)
        readout.press("Enter")
        readout.press("Tab")  # the readout lets go of the focus: a click after it is a click

    def click_button(self, text: str) -> None:
        self.page.locator("button.jupyter-button", has_text=text).first.click()

    def outputs_text(self) -> str:
        return "\n".join(self.page.locator(".jp-OutputArea-output").all_inner_texts())


def test_a_notebook_s_frame_drag_control_and_preset(browser, lab):
    nb = Notebook(browser, lab, "02_pcf.ipynb")
    first = nb.picture()
    w, h = (int(x) for x in SIZE.split("x"))
    assert abs(first.shape[1] - w) <= 2 and abs(first.shape[0] - h) <= 2, first.shape
    assert first.std() > 10, "the frame is blank"
    assert nb.outputs_text().count("check passed") == 2, nb.outputs_text()
    box = nb.frame.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    nb.page.mouse.move(x, y)
    nb.page.mouse.down()
    nb.page.mouse.move(x + 80, y, steps=8)
    nb.page.mouse.up()
    dragged = nb.changed(first, "a drag")
    nb.set_control("kernel", "1")  # the last cell left it at 21
    hard = nb.changed(dragged, "the kernel's control")
    nb.click_button("wide")
    nb.changed(hard, "the preset 'wide'")
    assert not nb.errors, nb.errors
    nb.page.close()


def test_the_compare_view_s_divider(browser, lab):
    nb = Notebook(browser, lab, "03_csm.ipynb")
    first = nb.picture()
    assert first.std() > 10, "the frame is blank"
    nb.set_control("divider", "0.1")
    moved = nb.changed(first, "the divider")
    # Left of the divider PCF, right of it CSM: moving it changes the columns between.
    cols = np.abs(moved - first).mean(axis=(0, 2))
    w = len(cols)
    assert cols[int(0.15 * w):int(0.45 * w)].mean() > cols[int(0.6 * w):].mean()
    assert not nb.errors, nb.errors
    nb.page.close()
