"""open_video: the reader's frames and metadata, checked against what `splashlab info --json`
prints and what `splashlab convert` writes, decoded here without the library."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import cli_json
from tiff16 import read_stack

import splashlab

FORMATS = ["cine", "cine-packed10", "tiff", "png"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_info_is_what_info_json_prints(cli, synth, fmt):
    path = synth(fmt)
    v = splashlab.open_video(path)
    assert v.info == cli_json(cli, "info", path, "--json")
    assert len(v) == v.info["frame_count"] == 54
    assert v.frame_shape == (240, 160)


@pytest.mark.parametrize("fmt", FORMATS)
def test_frames_are_what_convert_writes(cli, synth, fmt, tmp_path):
    path = synth(fmt)
    out = tmp_path / "converted.tif"
    cli("convert", path, out)
    written = read_stack(out)
    v = splashlab.open_video(path)
    assert len(written) == len(v)
    for k, frame in enumerate(v):
        assert frame.dtype == np.uint16 and frame.shape == (240, 160)
        np.testing.assert_array_equal(frame, written[k], err_msg=f"frame {k}")
    # The frames carry the drop: not a blank picture that would match anything blank.
    assert int(written[40].max()) - int(written[40].min()) > 500
    # 12-bit recordings stay in the reader's own values (convert writes them unscaled).
    assert int(v[0].max()) <= 2 ** v.info["bit_depth"] - 1


def test_indexing_slices_and_times(cli, synth, tmp_path):
    path = synth("cine")
    v = splashlab.open_video(path)
    cli("convert", path, tmp_path / "part.tif", "--frames", "10..20")
    part = np.stack(read_stack(tmp_path / "part.tif"))
    np.testing.assert_array_equal(v[10:20], part)
    np.testing.assert_array_equal(v[10:20:3], part[::3])
    np.testing.assert_array_equal(v[[12, 10]], part[[2, 0]])
    np.testing.assert_array_equal(v[-44], part[0])
    assert v[5:5].shape == (0, 240, 160)
    with pytest.raises(IndexError):
        v[54]
    t = v.times_s
    assert t is not None and t.shape == (54,)
    assert t[0] == v.info["first_frame_time_s"] and t[-1] == v.info["last_frame_time_s"]
    # .cine frame times are TIME64 stamps, whole nanoseconds and below: equal to 1/fps within 1 ns.
    np.testing.assert_allclose(np.diff(t), 1 / v.frame_rate, rtol=0, atol=1e-9)


def test_closed_video_says_so(synth):
    with splashlab.open_video(synth("tiff")) as v:
        assert v[0].shape == (240, 160)
    with pytest.raises(ValueError, match="closed"):
        v[0]
