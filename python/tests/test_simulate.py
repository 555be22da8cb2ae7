"""check and simulate: the same resolved scene and the same run as the command line, for a
file and for TOML text; Ctrl-C stops a run and leaves no output."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import numpy as np
import pytest
from conftest import SCENES, cli_json

import splashlab
from splashlab.tables import columns_from_csv

SCENE = SCENES / "bounce-2d.toml"
# A few contact times of the paper's 2D bounce: a second or two.
SHORT = {"run.duration_t0": 3, "run.snapshot_interval_t0": 1}
SHORT_CLI = ["--set", "run.duration_t0=3", "--set", "run.snapshot_interval_t0=1"]
# Wall-clock measurements, which differ between any two runs.
TIMINGS = {"wall_time_s", "setup_wall_time_s", "particle_steps_per_s", "timing"}


def without_timings(summary):
    return {k: v for k, v in summary.items() if k not in TIMINGS}


def test_check_is_what_check_json_prints(cli):
    assert splashlab.check(SCENE) == cli_json(cli, "check", SCENE, "--json")
    got = splashlab.check(SCENE, set={"liquid.stokes": 2})
    assert got == cli_json(cli, "check", SCENE, "--json", "--set", "liquid.stokes=2")
    assert got != splashlab.check(SCENE)


@pytest.fixture(scope="module")
def command_run(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "run"
    cli("simulate", SCENE, "--out", out, *SHORT_CLI, "--set", "run.seed=4")
    return out


def test_summary_and_timeseries_equal_the_commands(command_run, tmp_path):
    r = splashlab.simulate(SCENE, set=SHORT, seed=4, out=tmp_path / "run")
    want = json.loads((command_run / "summary.json").read_text())
    assert without_timings(r.summary) == without_timings(want)
    assert want["seed"] == 4 and want["steps"] > 100
    series = columns_from_csv((command_run / "timeseries.csv").read_text())
    assert list(r.timeseries) == list(series)
    for name, column in series.items():
        np.testing.assert_array_equal(r.timeseries[name], column, err_msg=name)
    n = want["particles"]
    assert r.positions_m.shape == (n, 3) and r.velocities_m_s.shape == (n, 3) and r.radii_m.shape == (n,)
    assert np.all(r.positions_m[:, 2] > 0) and np.all(r.radii_m > 0)
    for f in ["summary.json", "timeseries.csv", "scene.json"]:
        assert (tmp_path / "run" / f).exists(), f
    assert (tmp_path / "run" / "timeseries.csv").read_bytes() == (command_run / "timeseries.csv").read_bytes()
    # Another seed packs another drop: the seed reached the run.
    other = splashlab.simulate(SCENE, set=SHORT, seed=5)
    assert other.summary["seed"] == 5
    assert not np.array_equal(other.positions_m, r.positions_m)


def test_toml_text_runs_as_the_file(command_run):
    text = SCENE.read_text()
    r = splashlab.simulate(text, set=SHORT, seed=4, threads=1)
    want = json.loads((command_run / "summary.json").read_text())
    same = {k: v for k, v in without_timings(want).items() if k != "threads"}
    assert {k: v for k, v in without_timings(r.summary).items() if k != "threads"} == same
    assert r.out is None


def test_ctrl_c_stops_a_run_and_leaves_no_output(tmp_path):
    out = tmp_path / "run"
    # Thousands of contact times: minutes if nothing stops it.
    long = {"run.duration_t0": 5000, "run.snapshot_interval_t0": 1000}
    sent = []

    # This thread runs Python code while the run goes on, so it also shows the run released the
    # GIL: held, the signal would only be sent once the run had ended.
    def interrupt():
        time.sleep(0.8)
        sent.append(time.monotonic())
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    with pytest.raises(KeyboardInterrupt):
        splashlab.simulate(SCENE, set=long, out=out)
    raised = time.monotonic()
    assert sent, "the run ended before the signal was sent"
    assert raised - sent[0] < 1.0, f"KeyboardInterrupt came {raised - sent[0]:.2f} s after SIGINT"
    assert not out.exists()
    assert os.listdir(tmp_path) == [], f"left behind: {os.listdir(tmp_path)}"


def test_an_old_field_name_loads_with_a_deprecation_warning_naming_the_new_one():
    text = SCENE.read_text().replace("impact_speed_m_s", "speed_m_s")
    assert "impact_speed_m_s" not in text
    with pytest.warns(DeprecationWarning, match="drop.speed_m_s is an old name: read as drop.impact_speed_m_s"):
        old = splashlab.check(text)
    assert old["drop"]["impact_speed_m_s"] == splashlab.check(SCENE)["drop"]["impact_speed_m_s"]
    with pytest.warns(DeprecationWarning, match="the override drop.speed_m_s is an old name"):
        r = splashlab.simulate(SCENE, set={**SHORT, "drop.speed_m_s": 0.5})
    assert r.summary["impact_speed_m_s"] == 0.5
