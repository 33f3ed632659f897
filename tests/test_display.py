"""Multisampling where it pays: on for a GPU, off on a software renderer (Mesa's llvmpipe,
where 4x costs about 40% of the frame rate), a user's setting over either."""

import pyglet
import pytest

pyglet.options["headless"] = True

from test_window import make_app  # noqa: E402

from racer.cli import main  # noqa: E402
from racer.ui.display import SAMPLES, renderer, samples_for  # noqa: E402


@pytest.mark.parametrize("name", [
    "llvmpipe (LLVM 15.0.6, 256 bits)", "softpipe", "Mesa X11 swrast",
    "Software Rasterizer", "Google SwiftShader", "GDI Generic", "Apple Software Renderer"])
def test_auto_turns_multisampling_off_on_a_software_renderer(name):
    assert samples_for(name, "auto") == 0
    assert samples_for(name, "on") == SAMPLES


@pytest.mark.parametrize("name", ["NVIDIA GeForce RTX 3060/PCIe/SSE2",
                                  "AMD Radeon RX 6600 (radeonsi, navi23, LLVM 15.0.6)",
                                  "Mesa Intel(R) UHD Graphics 620 (KBL GT2)", "Apple M1", None])
def test_auto_keeps_multisampling_on_a_gpu_or_an_unknown_renderer(name):
    assert samples_for(name, "auto") == SAMPLES
    assert samples_for(name, "off") == 0


def test_the_window_follows_the_setting_on_this_renderer(tmp_path):
    for setting in ("auto", "on", "off"):
        window = make_app(tmp_path, antialias=setting)
        assert window.config.samples == samples_for(renderer(), setting), setting
        window.close()


def test_play_refuses_an_unknown_antialias_setting(capsys):
    with pytest.raises(SystemExit) as done:
        main(["play", "--headless", "--antialias", "4x"])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--antialias" in err and "'auto', 'on', 'off'" in err
