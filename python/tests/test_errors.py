"""Bad input raises splashlab.InputError (a ValueError) with the library's message, which names
the file and the field or the argument; the command line exits 2 on the same input with the
same message."""

from __future__ import annotations

import pytest
from conftest import SCENES

import splashlab

SCENE = SCENES / "bounce-2d.toml"


def raises_input(match, f, *args, **kwargs):
    with pytest.raises(splashlab.InputError, match=match) as e:
        f(*args, **kwargs)
    assert isinstance(e.value, ValueError)
    return str(e.value)


def test_the_exception_classes():
    assert issubclass(splashlab.InputError, ValueError)
    assert issubclass(splashlab.InputError, splashlab.SplashlabError)


def test_a_missing_recording(tmp_path):
    raises_input(str(tmp_path / "none.cine"), splashlab.open_video, tmp_path / "none.cine")


def test_a_file_that_is_no_recording(cli, tmp_path):
    bad = tmp_path / "bad.cine"
    bad.write_bytes(b"not a cine file at all")
    message = raises_input(r"bad\.cine: byte 0: .*\.cine file", splashlab.open_video, bad)
    p = cli("info", bad, check=False)
    assert p.returncode == 2 and p.stderr.strip() == f"error: {message}"


def test_a_damaged_cine_names_the_offset(synth, tmp_path):
    cut = tmp_path / "cut.cine"
    cut.write_bytes(synth("cine").read_bytes()[:300])
    raises_input(r"cut\.cine: .*byte", splashlab.open_video, cut)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(view="sideways"), r"^view: \"sideways\": expected"),
        (dict(centroid="middle"), r"^centroid: "),
        (dict(fps=-1.0), r"^fps: expected a positive frame rate"),
        (dict(particle="P9", liquid="water"), r"particle: .*P9"),
        (dict(particle="P2"), r"^particle: give both particle and liquid"),
        (dict(phi=1.5), r"^phi: "),
        (dict(roi=(10, 10, 5, 5)), r"^roi: "),
        (dict(background_frames="5..2"), r"^background_frames: 5..2"),
        (dict(background_frames=(0, 999)), r"^background_frames: 0..999"),
        (dict(background="missing.png"), r"missing\.png"),
        (dict(scale_um_per_px=None), r"^scale_um_per_px: "),
    ],
)
def test_bad_analysis_options(synth, kwargs, match):
    options = dict(view="side", scale_um_per_px=20.0)
    options.update(kwargs)
    raises_input(match, splashlab.analyze, synth("tiff"), **options)


def test_an_out_folder_that_is_not_an_earlier_output(synth, tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    raises_input(r"out", splashlab.analyze, synth("tiff"), view="side", scale_um_per_px=20.0, out=tmp_path)
    assert (tmp_path / "mine.txt").read_text() == "keep me"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(particle="P9", liquid="water", impact_speed_m_s=1.0), r"particle: .*P9"),
        (dict(particle="P2", liquid="water", impact_speed_m_s=-1.0), r"impact_speed_m_s: "),
        (dict(particle="P2", liquid="water", impact_speed_m_s=1.0, beta=2.0), r"beta: "),
        (dict(particle="P2", liquid="water"), r"^impact_speed_m_s: "),
        (dict(liquid="water", impact_speed_m_s=1.0), r"^radius_m: give particle or radius_m"),
    ],
)
def test_bad_numbers(kwargs, match):
    raises_input(match, splashlab.numbers, **kwargs)


def test_a_scene_file_with_a_bad_field(cli, tmp_path):
    bad = tmp_path / "scene.toml"
    bad.write_text(SCENE.read_text().replace("stokes = 0.25", 'stokes = "low"'))
    message = raises_input(r"scene\.toml: .*liquid\.stokes", splashlab.check, bad)
    p = cli("check", bad, check=False)
    assert p.returncode == 2 and p.stderr.strip() == f"error: {message}"
    raises_input(r"scene\.toml: .*liquid\.stokes", splashlab.simulate, bad)


def test_scene_text_and_overrides(tmp_path):
    text = SCENE.read_text().replace("dimensions = 2", "dimensions = 4")
    raises_input(r"^\(scene text\): dimensions: expected 2 or 3, got 4", splashlab.check, text)
    raises_input(r"bounce-2d\.toml: .*liquid\.viscosity_pa_s", splashlab.check, SCENE, set={"liquid.viscosity_pa_s": "thick"})
    raises_input(r"^set: ", splashlab.check, SCENE, set=["no equals sign"])
    raises_input(r"^threads: expected at least 1", splashlab.simulate, SCENE, threads=0)
    raises_input(str(tmp_path / "none.toml"), splashlab.simulate, tmp_path / "none.toml")
    assert not (tmp_path / "run").exists()


def test_numbers_takes_the_old_speed_keyword_with_a_deprecation_warning():
    want = splashlab.numbers(particle="P2", liquid="water", impact_speed_m_s=1.3)
    with pytest.warns(DeprecationWarning, match="speed_m_s is an old name: read as impact_speed_m_s"):
        assert splashlab.numbers(particle="P2", liquid="water", speed_m_s=1.3) == want
    raises_input(r"keep only impact_speed_m_s", splashlab.numbers, particle="P2", speed_m_s=1.0, impact_speed_m_s=1.0)
