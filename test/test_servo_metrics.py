"""Servo library without a model: drive map, head angle, script, metrics."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from trum_ros.servo.controller import DriveMap, Measurement, ServoParams, TrackServo, head_angle_rad
from trum_ros.servo.loop import ScriptRunner, ScriptStep, follow_samples, seek_script
from trum_ros.servo.metrics import (
    SeekTracker, following_metrics, format_metrics, metrics_dict, seek_metrics, settle_time,
)
from trum_ros.servo.speed_map import SpeedMap, speed_map_at

#: the default motor's drive frequency
DRIVE_HZ = 121e3


@pytest.mark.parametrize("mode", ["amplitude", "phase", "frequency"])
def test_drive_map_direction_by_the_phase_sign_and_magnitude_by_the_mode(mode):
    p = ServoParams(drive_mode=mode)
    drive = DriveMap(p, DRIVE_HZ)
    forward, backward, off = drive(0.5), drive(-0.5), drive(0.0)
    assert forward.phase_rad < 0 < backward.phase_rad  # φ = −90° turns the rotor in +z
    assert off.amplitude_A_V == off.amplitude_B_V == 0.0
    full, small, tiny = drive(1.0), drive(0.1), drive(1e-6)
    if mode == "amplitude":
        assert full.amplitude_A_V == p.max_voltage_V > small.amplitude_A_V > tiny.amplitude_A_V > 0
        assert full.frequency_Hz == small.frequency_Hz == tiny.frequency_Hz == 121e3
    elif mode == "phase":
        assert full.phase_rad == pytest.approx(-math.pi / 2)
        assert math.sin(-small.phase_rad) == pytest.approx(0.1)
    else:  # the frequency over the fastest fifth of the speeds, the voltage at 128 kHz below
        half = drive(0.5)
        assert full.frequency_Hz == 121e3 < half.frequency_Hz < small.frequency_Hz == tiny.frequency_Hz == 128e3
        assert full.amplitude_A_V == pytest.approx(half.amplitude_A_V) == p.max_voltage_V
        assert p.max_voltage_V > small.amplitude_A_V > tiny.amplitude_A_V
    if mode != "phase":
        assert full.phase_rad == -math.pi / 2 and tiny.phase_rad == -math.pi / 2  # a travelling wave
    assert drive(3.0) == full  # saturates


@pytest.mark.parametrize("mode", ["amplitude", "frequency"])
def test_speed_maps_return_their_own_points_and_fall_to_zero_volts(mode):
    speed_map = speed_map_at(mode, DRIVE_HZ)
    for speed, volts, frequency in zip(speed_map.speed_track_s, speed_map.amplitude_V, speed_map.frequency_Hz):
        assert speed_map.drive(speed) == pytest.approx((volts, frequency), rel=1e-9)
        assert speed_map.drive(-speed) == speed_map.drive(speed)
    slowest = speed_map.speed_track_s[0]
    # below the slowest point the speed goes as V²
    assert speed_map.drive(slowest / 4)[0] == pytest.approx(speed_map.amplitude_V[0] / 2)
    assert speed_map.drive(0.0)[0] == 0.0
    assert speed_map.drive(10 * speed_map.top_speed_track_s) == speed_map.drive(speed_map.top_speed_track_s)
    speeds = np.geomspace(1e-3, 2 * speed_map.top_speed_track_s, 200)
    drives = np.array([speed_map.drive(s) for s in speeds])
    # a faster speed never takes less voltage nearer to the resonance
    assert np.all(np.diff(drives[:, 0]) >= 0) and np.all(np.diff(drives[:, 1]) <= 0)


def test_a_speed_map_rejects_speeds_that_do_not_rise():
    with pytest.raises(ValueError, match="increasing"):
        SpeedMap((1.0, 1.0), (1.0, 2.0), (121e3, 121e3))
    with pytest.raises(ValueError, match="two or more"):
        SpeedMap((1.0,), (1.0,), (121e3,))


def test_servo_params_reject_nonsense():
    with pytest.raises(ValueError, match="drive_mode"):
        ServoParams(drive_mode="pwm")
    with pytest.raises(ValueError, match="track_pitch_m"):
        ServoParams(track_pitch_m=-1.0)
    with pytest.raises(ValueError, match="release_band_track"):
        ServoParams(hold_band_track=0.2, release_band_track=0.1)
    assert ServoParams().track_per_rad == pytest.approx(0.02 / 75e-9)


def test_head_angle_follows_the_tip_across_a_turn():
    theta = 2 * math.pi * 3 + 0.1
    tip = (0.02 * math.cos(theta + 1e-6), 0.02 * math.sin(theta + 1e-6))
    assert head_angle_rad(theta, *tip) == pytest.approx(theta + 1e-6, abs=1e-12)


def test_controller_pushes_towards_the_target_and_rejects_a_non_finite_target():
    servo = TrackServo(ServoParams(), DRIVE_HZ)
    servo.step(Measurement(0.0, 0.0, 0.0, (0.02, 0.0, 0.0)))
    servo.set_target(10.0)
    drive = servo.step(Measurement(4e-5, 0.0, 0.0, (0.02, 0.0, 0.0)))
    assert servo.state.pes_track == pytest.approx(-10.0)
    assert servo.state.effort > 0 and drive.phase_rad < 0
    with pytest.raises(ValueError):
        servo.set_target(math.nan)


def test_script_runner_hands_out_targets_then_stops():
    runner = ScriptRunner([ScriptStep(0.0, 2), ScriptStep(5.0, 3)])
    assert [runner.target() for _ in range(6)] == [0.0, 0.0, 5.0, 5.0, 5.0, None]
    p = ServoParams()
    steps = seek_script([1, 10, 1000], p, dwell_s=1e-3, follow_revolutions=2)
    assert [s.target_track for s in steps] == [0.0, 1.0, 11.0, 1011.0, 1011.0]
    assert steps[3].samples == 2 * steps[1].samples  # a 1000-track seek dwells twice as long
    assert (steps[-1].samples - 1) / p.sample_rate_Hz >= 2 * 60 / p.spindle_rpm
    assert follow_samples(2, p) == steps[-1].samples


def test_settle_time_and_overshoot():
    t = np.arange(10) * 1e-4
    pes = np.array([-10, -5, -1, 0.3, 0.12, -0.05, 0.08, 0.02, 0.01, 0.0])
    assert settle_time(t, pes, 0.1) == pytest.approx(5e-4)
    assert settle_time(t, pes, 0.15) == pytest.approx(4e-4)
    assert math.isnan(settle_time(t, np.r_[pes[:-1], 0.5], 0.1))
    target = np.r_[0.0, np.full(9, 10.0)]
    seek = seek_metrics(t, np.r_[0.0, pes[1:]], target)[0]
    assert seek.distance_track == 10.0 and seek.overshoot_track == pytest.approx(0.3)
    assert seek.overshoot_percent == pytest.approx(3.0)
    assert "+10" in format_metrics(metrics_dict([seek], None))


def test_following_splits_repeatable_and_non_repeatable_parts():
    rev, per_rev, revs = 60 / 7200, 200, 8
    t = np.arange(revs * per_rev + 1) * rev / per_rev
    rro = 0.05 * np.sin(2 * np.pi * t / rev) + 0.02 * np.cos(6 * np.pi * t / rev)
    nrro = np.random.default_rng(1).normal(0.0, 0.01, t.size)
    f = following_metrics(t, 0.3 + rro + nrro, rev, per_rev)
    assert f.revolutions == revs
    assert f.pes_mean_track == pytest.approx(0.3, abs=0.003)
    assert f.rro_3sigma_track == pytest.approx(3 * np.sqrt(0.05 ** 2 / 2 + 0.02 ** 2 / 2), rel=0.05)
    # the NSS NRPE: the per-sector variance about the sector's mean, unbiased (N − 1)
    assert f.nrro_3sigma_track == pytest.approx(0.03, rel=0.1)
    assert f.rro_significant
    with pytest.raises(ValueError, match="two whole revolutions"):
        following_metrics(t[:per_rev], rro[:per_rev], rev, per_rev)


def test_the_optional_friction_hold_switches_the_drive_off_and_releases():
    servo = TrackServo(ServoParams(hold_band_track=0.05), DRIVE_HZ)
    held = servo.step(Measurement(0.0, 0.0, 0.0, (0.02, 0.0, 0.0)))
    assert servo.state.mode == "hold" and held.amplitude_A_V == held.amplitude_B_V == 0.0
    servo.set_target(0.2)
    driven = servo.step(Measurement(4e-5, 0.0, 0.0, (0.02, 0.0, 0.0)))
    assert servo.state.mode == "seek" and driven.amplitude_A_V > 0


def test_seek_tracker_gives_the_whole_runs_seek_metrics_chunk_by_chunk():
    """Damped seeks (one that never settles, one that starts settled, a first sample that is
    already a seek), cut into chunks of 1 to 40 samples, so that chunk edges fall on samples
    outside the band and right after them: each seek's figures as from the whole run, when
    the next seek starts."""
    rng = np.random.default_rng(3)
    t = np.arange(600) * 1e-4
    target = np.repeat([2.0, 12.0, 11.0, 11.05, 3.0, 4.0], 100)
    error = np.empty_like(t)
    for k in range(0, 600, 100):
        step = target[k] - (target[k - 1] if k else 0.0)
        decay = 0.0 if k == 400 else 0.08  # never settles: cut at full error
        error[k:k + 100] = -step * np.exp(-decay * np.arange(100)) * np.cos(0.3 * np.arange(100))
    # the whole run with a sample on track 0 before it: the first sample is a seek from there
    expected = seek_metrics(np.r_[-1e-4, t], np.r_[0.0, error], np.r_[0.0, target])
    tracker, got, k = SeekTracker(0.0), [], 0
    while k < t.size:
        n = int(rng.integers(1, 41))
        got += tracker.add(t[k:k + n], error[k:k + n], target[k:k + n])
        k += n
    assert len(got) == 5 == len(expected) - 1  # the last seek is still open
    assert got[0].settle_write_s > 0 and got[3].settle_write_s == 0.0 and math.isnan(got[4].settle_read_s)
    for g, e in zip(got, expected):
        assert dataclasses.astuple(g) == pytest.approx(dataclasses.astuple(e), nan_ok=True, rel=0, abs=0)
