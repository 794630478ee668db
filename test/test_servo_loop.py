"""The servo in-process with the averaged model: seeks settle and stay, also with imperfections."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trum_ros.cli import main
from trum_ros.io.mcap_log import open_log
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.params import load_params
from trum_ros.resources import config_path
from trum_ros.servo.controller import ServoParams
from trum_ros.servo.loop import evaluate, run_in_process, seek_script

#: the averaged model at its 10 µs step (the 20 µs default diverges after ~10 ms at 0 V)
OVERRIDES = ["averaged.time_step_s=1e-5", "solver.initial_spin_rad_s=0"]


def _seek(config: str, length: float, dwell_s: float = 6e-3, **servo):
    sp = ServoParams(**servo)
    params = load_params(config_path(config), OVERRIDES)
    record = run_in_process(AveragedStepper(params), sp, seek_script([length], sp, dwell_s))
    return record.arrays(), evaluate(record, sp, 0)[0][0]


@pytest.mark.parametrize("config, settle_s, overshoot_track", [
    ("hdd_pull_spring.yaml", 3.5e-3, 0.01),
    # case 3: the tilt and the bias torque ring the spring's radial mode (≈ 1 kHz), which
    # moves the head across the tracks and makes the settling slower
    ("thesis_case3.yaml", 6e-3, 0.5)])
def test_ten_track_seek_settles_within_a_tenth_of_a_track_and_stays(config, settle_s, overshoot_track):
    a, seek = _seek(config, 10.0, dwell_s=7e-3)
    assert seek.distance_track == 10.0
    assert math.isfinite(seek.settle_write_s) and seek.settle_write_s < settle_s
    settled = a["t_s"] >= seek.start_s + seek.settle_write_s
    assert np.all(np.abs(a["pes_track"][settled]) <= 0.1)
    assert settled.sum() >= 25  # stays for at least 1 ms of samples
    assert seek.overshoot_track < overshoot_track


def test_a_reverse_seek_turns_the_rotor_the_other_way():
    a, seek = _seek("hdd_pull_spring.yaml", -10.0, dwell_s=5e-3)
    assert seek.distance_track == -10.0
    assert a["omega_z_rad_s"].min() < 0 < -a["omega_z_rad_s"].min()
    drive = a["drive"]
    assert np.all(drive[a["effort"] < 0, 2] > 0)  # φ > 0 turns the rotor in −z
    assert abs(a["pes_track"][-1]) < 0.1


def test_trum_servo_in_process_prints_metrics_and_writes_the_pes_log(tmp_path, capsys):
    out = tmp_path / "servo.mcap"
    args = ["servo", "--in-process", "--seeks", "1", "--dwell", "2e-3", "--revolutions", "2", "--json",
            "--out", str(out)] + [f"--set={o}" for o in OVERRIDES]
    assert main(args) == 0
    import json
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["seeks"][0]["distance_track"] == 1.0
    following = metrics["following"]
    assert following["revolutions"] == 2
    assert following["pes_3sigma_track"] < 0.1
    assert following["rro_3sigma_track"] <= following["pes_3sigma_track"] + 1e-12
    log = open_log(out)
    assert log.count("/trum/servo/pes") > 400


def test_the_report_has_a_row_per_case_and_both_plots(tmp_path):
    from trum_ros.servo.report import CASES, write_report

    path = write_report(tmp_path, ServoParams(spindle_rpm=15000.0), [1.0], 1e-3, 2, workers=1,
                        average_dwell_s=1e-3)
    text = path.read_text()
    for label, _, _ in CASES:
        assert f"| {label} |" in text
    assert "900 rpm at 4 N·mm" in text and "8–12 ms" in text and "75 nm" in text
    for png in ("servo_seeks.png", "servo_pes.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
