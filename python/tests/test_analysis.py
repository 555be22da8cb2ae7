"""analyze: the same summary and tables as `splashlab analyze` on the same recording."""

from __future__ import annotations

import json

import numpy as np
import pytest

import splashlab
from splashlab.tables import columns_from_csv

OPTIONS = dict(view="side", scale_um_per_px=20.0, particle="P3", liquid="silicone-oil-1055")
CLI_OPTIONS = ["--view", "side", "--scale-um-per-px", "20", "--particle", "P3", "--liquid", "silicone-oil-1055"]


@pytest.fixture(scope="module")
def command_output(cli, synth, tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis") / "a"
    cli("analyze", synth("tiff"), *CLI_OPTIONS, "--out", out)
    return out


def assert_columns_equal(got, want):
    assert list(got) == list(want)
    for name in want:
        if want[name].dtype == np.float64:
            np.testing.assert_array_equal(got[name], want[name], err_msg=name)  # NaN == NaN here
        else:
            assert got[name].tolist() == want[name].tolist(), name


def test_summary_and_tables_equal_the_commands(synth, command_output):
    r = splashlab.analyze(str(synth("tiff")), **OPTIONS)
    want = json.loads((command_output / "summary.json").read_text())
    assert r.summary == want
    # The recording bounces (as the command says): the comparison is of a real result.
    assert want["bounced"] is True and abs(want["impact_speed_m_s"] - 0.5) < 0.005
    assert_columns_equal(r.frames, columns_from_csv((command_output / "frames.csv").read_text()))
    assert_columns_equal(r.ejecta, columns_from_csv((command_output / "ejecta.csv").read_text()))
    assert r.frames["time_s"].dtype == np.float64 and len(r.frames["frame"]) == 54
    assert r.frames["drop_found"].dtype == bool
    assert np.isnan(r.frames["height_m"]).sum() < 54
    assert r.out is None


def test_an_open_video_and_out_give_the_same(synth, command_output, tmp_path):
    v = splashlab.open_video(synth("tiff"))
    r = splashlab.analyze(v, **OPTIONS, out=tmp_path / "a")
    assert r.summary == json.loads((command_output / "summary.json").read_text())
    assert r.out == (tmp_path / "a").resolve() or r.out == tmp_path / "a"
    for f in ["frames.csv", "ejecta.csv", "summary.json", "height.svg", "review.html"]:
        assert (tmp_path / "a" / f).read_bytes() == (command_output / f).read_bytes(), f
    # The video is still usable after the analysis read it.
    assert v[0].shape == (240, 160)


def test_dataframes_when_pandas_is_installed(synth):
    pd = pytest.importorskip("pandas", reason="pandas is not installed; the DataFrame views are optional")
    r = splashlab.analyze(synth("tiff"), **OPTIONS)
    df = r.frames_df()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(r.frames)
    assert len(df) == 54
    assert list(r.ejecta_df().columns) == list(r.ejecta)
