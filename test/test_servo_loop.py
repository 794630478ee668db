"""The servo in-process with the averaged model: seeks settle and stay, also with imperfections."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from trum_ros.cli import main
from trum_ros.io.mcap_log import open_log
from trum_ros.model.api import DriveCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import load_params
from trum_ros.resources import config_path
from trum_ros.servo.controller import ServoParams, realtime_params
from trum_ros.servo.loop import SCRIPT_TIMING, SERVO_MOTOR_OVERRIDES, evaluate, run_in_process, seek_script

#: every run starts from rest, the arm between the HDD's crash stops (as `trum servo` runs)
OVERRIDES = ["solver.initial_spin_rad_s=0", *SERVO_MOTOR_OVERRIDES]


def _seek(config: str, length: float, dwell_s: float = 6e-3, **servo):
    sp = ServoParams(**servo)
    params = load_params(config_path(config), OVERRIDES)
    record = run_in_process(AveragedStepper(params), sp, seek_script([length], sp, dwell_s))
    return record.arrays(), evaluate(record, sp, 0)[0][0]


@pytest.mark.parametrize("mode, config, settle_s, overshoot_track", [
    # speed source: the teeth grip the rotor, friction holds it on the track with the drive off
    ("amplitude", "hdd_pull_spring.yaml", 1.5e-3, 0.01),
    ("amplitude", "thesis_case3.yaml", 1.5e-3, 0.1),
    ("amplitude", "thesis_case4.yaml", 1.5e-3, 0.1),
    ("frequency", "hdd_pull_spring.yaml", 2e-3, 0.2),
    ("frequency", "thesis_case3.yaml", 2e-3, 0.2),
    # floating double integrator: case 3's tilt and bias torque ring the spring's radial
    # mode (≈ 1 kHz), which moves the head across the tracks and makes the settling slower
    ("phase", "hdd_pull_spring.yaml", 3.5e-3, 0.01),
    ("phase", "thesis_case3.yaml", 6e-3, 0.6)])
def test_ten_track_seek_settles_within_a_tenth_of_a_track_and_stays(mode, config, settle_s, overshoot_track):
    a, seek = _seek(config, 10.0, dwell_s=7e-3, drive_mode=mode)
    assert seek.distance_track == 10.0
    assert math.isfinite(seek.settle_write_s) and seek.settle_write_s < settle_s
    settled = a["t_s"] >= seek.start_s + seek.settle_write_s
    assert np.all(np.abs(a["pes_track"][settled]) <= 0.1)
    assert settled.sum() >= 25  # stays for at least 1 ms of samples
    assert seek.overshoot_track < overshoot_track


def test_a_seek_beyond_the_crash_stop_ends_pressed_on_it():
    """Stops 10 mrad (2667 tracks) either side: a 4000-track seek runs into the stop at full
    effort and rests there, pressed in by the stall torque over the stop's stiffness
    (1.8 mN·m / 10 N·m/rad: 49 tracks), without divergence."""
    sp = ServoParams()
    params = load_params(None, [*OVERRIDES, "support.stroke_rad=0.02"])
    record = run_in_process(AveragedStepper(params), sp, seek_script([4000.0], sp, 8e-3))
    a = record.arrays()
    stop_track = 0.01 * sp.track_per_rad
    last = a["t_s"] >= a["t_s"][-1] - 2e-3
    assert np.all(np.isfinite(a["head_track"]))
    # the impact presses in by less than the static 49 tracks plus v·√(I/k) at the fastest speed
    impact_track = np.max(np.abs(a["omega_z_rad_s"])) * math.sqrt(
        params.rotor.inertia_axial_kg_m2 / params.support.stop_stiffness_Nm_rad) * sp.track_per_rad
    assert np.all(np.abs(a["head_track"]) < stop_track + 49.0 + impact_track)
    assert np.all((stop_track + 40.0 < np.abs(a["head_track"][last])) & (np.abs(a["head_track"][last]) < stop_track + 55.0))
    assert np.max(np.abs(a["omega_z_rad_s"][last])) < 0.05


def test_amplitude_mode_holds_the_rotor_still_on_the_track_with_the_drive_off():
    """At the target the speed command, and with it the voltage, goes to zero: the rotor
    stands on the teeth (no wave, no vibration), so the PES is what the seek left."""
    a, seek = _seek("hdd_pull_spring.yaml", 10.0, dwell_s=5e-3)
    last = a["t_s"] >= seek.start_s + 3e-3
    assert np.all(np.asarray(a["drive"])[last, 0] < 0.05)  # volts
    assert np.max(np.abs(a["omega_z_rad_s"][last])) < 1e-4
    assert np.ptp(a["pes_track"][last]) < 0.01


@pytest.mark.parametrize("mode, config, settle_s", [
    ("amplitude", "hdd_pull_spring.yaml", (10e-3, 40e-3)),
    ("amplitude", "thesis_case3.yaml", (10e-3, 40e-3)),
    # phase mode: 36 ms on both (with a 0.01 rad/s spin-rate error floor the default motor
    # hunted at ±0.2 track, docs/servo.md)
    ("phase", "hdd_pull_spring.yaml", (20e-3, 100e-3)),
    ("phase", "thesis_case3.yaml", (20e-3, 100e-3))])
def test_realtime_gains_settle_a_ten_track_seek_with_the_one_period_delay(mode, config, settle_s):
    """The realtime sim acts on a command one 2 ms period late: the realtime gains still
    settle within ±0.1 track and stay (≈ 25× slower than lockstep)."""
    sp = realtime_params(drive_mode=mode)
    timing = SCRIPT_TIMING["realtime"]
    record = run_in_process(AveragedStepper(load_params(config_path(config), OVERRIDES)), sp,
                            seek_script([10.0], sp, timing["dwell_s"], 0, timing["lead_s"]), delay_samples=1)
    a, seek = record.arrays(), evaluate(record, sp, 0)[0][0]
    assert settle_s[0] < seek.settle_write_s < settle_s[1]
    settled = a["t_s"] >= seek.start_s + seek.settle_write_s
    assert np.all(np.abs(a["pes_track"][settled]) <= 0.1)
    assert settled.sum() >= 20
    assert seek.overshoot_track < 1.0


class _CommandLog:
    """A stepper that logs the drive each period runs with (its head never moves)."""

    def __init__(self):
        self.params = load_params(None)
        self.drives = []
        self.t_s = 0.0
        self._drive = None

    def set_drive(self, drive):
        self._drive = drive

    def advance(self, duration_s):
        """The period's drive into the log; a still head as the sample at its end."""
        self.drives.append(self._drive)
        self.t_s += duration_s
        return SimpleNamespace(t_s=np.array([self.t_s]), theta_z_rad=np.zeros(1),
                               angular_velocity_rad_s=np.zeros((1, 3)), arm_tip_position_m=np.array([[0.02, 0.0, 0.0]]))


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_each_command_drives_the_period_delay_samples_after_its_sample(delay):
    sp = ServoParams(sample_rate_Hz=1000.0)
    stepper = _CommandLog()
    record = run_in_process(stepper, sp, seek_script([5.0], sp, 5e-3, 0, 2e-3), delay_samples=delay)
    commanded = [DriveCommand(*d) for d in record.drive]
    idle = stepper.drives[0]
    assert idle.amplitude_A_V == 0.0
    assert stepper.drives[:1 + delay] == [idle] * (1 + delay)
    # period k + 1 + delay runs with the command of sample k (the sample at the end of period k)
    assert stepper.drives[1 + delay:] == commanded[:len(stepper.drives) - 1 - delay]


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
    from trum_ros.servo.sensed_report import SENSED_CASES

    path = write_report(tmp_path, ServoParams(spindle_rpm=15000.0), [1.0], 1e-3, 2, workers=1,
                        average_dwell_s=1e-3)
    text = path.read_text()
    for label, _, _ in CASES:
        assert f"| {label} |" in text
    assert "900 rpm at 4 N·mm" in text and "8–13 ms" in text and "75 nm" in text
    for label, *_ in SENSED_CASES:
        assert f"| {label} |" in text
    assert "| VCM datasheet (typical drive) |" in text
    for png in ("servo_seeks.png", "servo_pes.png", "sensed_seeks.png", "sensed_settle.png", "sensed_pes.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"


def test_servo_set_takes_numbers_as_floats_and_names_a_bad_value():
    import argparse

    from trum_ros.cli.servo import servo_params

    def params(*texts, timing="lockstep"):
        return servo_params(argparse.Namespace(servo_overrides=list(texts), timing=timing), 0.02)

    sp = params("speed_integral_gain_1_s2=1e8", "sample_rate_Hz=1000", "drive_mode=amplitude")
    assert sp.speed_integral_gain_1_s2 == 1e8 and isinstance(sp.sample_rate_Hz, float)
    assert sp.drive_mode == "amplitude"
    assert params(timing="realtime").sample_rate_Hz == realtime_params().sample_rate_Hz
    with pytest.raises(ParameterError, match="track_pitch_m must be a number"):
        params("track_pitch_m=fine")
    with pytest.raises(ParameterError, match="key must be one of"):
        params("gain=3")


@pytest.mark.parametrize("mode, volts, frequency_Hz", [
    ("amplitude", 1.0, 121e3), ("amplitude", 8.0, 121e3), ("frequency", 50.0, 126e3), ("frequency", 4.0, 128e3)])
def test_the_speed_maps_are_the_default_motors_steady_speeds(mode, volts, frequency_Hz):
    """The servo's speed maps are measurements of the model: re-measured, a point agrees
    (a changed model shows here as a stale map)."""
    from trum_ros.servo.speed_map import speed_map_at, steady_speed_rad_s

    params = load_params(None, ["solver.initial_spin_rad_s=0"])  # a free rotor, as the maps are measured
    speed_map = speed_map_at(mode, params.drive.frequency_Hz)
    k = list(zip(speed_map.amplitude_V, speed_map.frequency_Hz)).index((volts, frequency_Hz))
    speed = abs(steady_speed_rad_s(params, volts, frequency_Hz)) * ServoParams().track_per_rad
    assert speed == pytest.approx(speed_map.speed_track_s[k], rel=0.03)


def test_the_demo_and_the_servo_drive_at_the_configs_drive_frequency():
    """The drive frequency has one source, the motor's config: changed there, the demo
    profile and the servo (idle, every mode's commands) drive at it."""
    params = load_params(None, OVERRIDES + ["drive.frequency_Hz=119e3"])
    pytest.importorskip("rclpy")
    from trum_ros.nodes.demo import demo_profile

    assert {segment.drive[3] for segment in demo_profile(params.drive)} == {119e3}
    for mode in ("amplitude", "phase", "frequency"):
        sp = ServoParams(drive_mode=mode)
        record = run_in_process(AveragedStepper(params), sp, seek_script([1000.0], sp, 0.2e-3, lead_s=0.1e-3))
        frequencies = np.asarray(record.drive)[:, 3]
        if mode == "frequency":  # the speed map's 0–7 kHz above the drive frequency (121–128 kHz by default)
            assert np.all((frequencies >= 119e3) & (frequencies <= 126e3))
        else:
            assert np.all(frequencies == 119e3)


def test_the_phase_modes_gain_is_the_default_motors():
    """The phase mode's A is a measurement of the model: re-measured, it agrees (a changed
    model's plant shows here as a stale gain, as it did when the contact quadrature
    changed)."""
    from trum_ros.servo.push_gain import phase_acceleration_rad_s2

    sp = ServoParams()
    measured = phase_acceleration_rad_s2(load_params(None, OVERRIDES)) * sp.track_per_rad
    assert measured == pytest.approx(sp.acceleration_track_s2, rel=0.03)
