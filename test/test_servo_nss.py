"""The NSS benchmark's pieces: disturbances as defined, the metric on raw samples, the VCM
plant sampled exactly, the controller plug-ins, and both plants in the sensed loop."""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from trum_ros.cli import main
from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import load_params
from trum_ros.resources import config_path
from trum_ros.servo.benchmark_run import BenchmarkSetup, run_benchmark
from trum_ros.servo.disturbances import (NSS_PITCH_M, Disturbances, NssDisturbanceParams, force_sigma_A,
                                         rro_sequence_track)
from trum_ros.servo.pes_metric import pes_metrics
from trum_ros.servo.plugins import ControllerContext, LtiController, load_controller, nss_pid, sensed_servo_params
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import VcmActuator, run_sensed
from trum_ros.servo.vcm_plant import VcmParams, continuous_plant, sampled_plant, vcm_plant

TIMING = SectorTiming()
SECTORS = TIMING.sectors_per_revolution


def _only(source: str, **more) -> NssDisturbanceParams:
    """The benchmark's disturbances with every other source's gain 0."""
    return NssDisturbanceParams(**{f"{s}_gain": float(s == source) for s in ("rro", "flutter", "noise", "force")},
                                **more)


def test_the_servo_rate_is_sectors_times_revolutions_per_second():
    assert TIMING.sample_rate_Hz == pytest.approx(26400.0)
    assert TIMING.hold_period_s == pytest.approx(TIMING.sample_period_s / 2)
    with pytest.raises(ParameterError, match="computation_delay_s"):
        SectorTiming(multirate_output=True, computation_delay_s=20e-6)


def test_runout_harmonics_and_written_in_sequence_have_the_3sigma_of_their_definition():
    samples = 50 * SECTORS
    harmonics = Disturbances.nss(_only("rro", written_in_rro=False), TIMING, samples, 4).runout_m
    amplitudes = np.array(NssDisturbanceParams().rro_harmonic_amplitude_m)
    assert 3 * harmonics.std() == pytest.approx(3 * math.sqrt(np.sum(amplitudes ** 2) / 2), rel=0.05)
    written = Disturbances.nss(_only("rro", rro_harmonic_amplitude_m=[0.0, 0.0, 0.0]), TIMING, samples, 4).runout_m
    assert 3 * written.std() == pytest.approx(3 * rro_sequence_track().std() * NSS_PITCH_M, rel=0.05)
    both = Disturbances.nss(_only("rro"), TIMING, samples, 4).runout_m
    np.testing.assert_array_equal(both[:SECTORS], both[-SECTORS:])  # the same every revolution


def test_flutter_has_the_3sigma_its_modes_spectra_imply():
    p = _only("flutter")
    # each mode A·2ζω²/(s² + 2ζωs + ω²) under white noise of two-sided density ½ /Hz: A²ζω/2
    variance = sum(a * a * z * 2 * math.pi * f / 2 for a, z, f in
                   zip(p.flutter_amplitude_m_sqrt_s, p.flutter_damping, p.flutter_frequency_Hz))
    flutter = Disturbances.nss(p, TIMING, 1000 * SECTORS, 3).flutter_m
    assert 3 * flutter.std() == pytest.approx(3 * math.sqrt(variance), rel=0.05)
    assert 3 * flutter.std() / NSS_PITCH_M == pytest.approx(0.052, rel=0.05)  # ≈ 5 % of the benchmark's track


def test_sensor_noise_and_force_disturbance_have_their_sigma():
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, 200 * SECTORS, 2)
    assert d.noise_m.std() == pytest.approx(0.015 * NSS_PITCH_M, rel=0.05)
    assert force_sigma_A(NssDisturbanceParams(), TIMING) == pytest.approx(1e-4 * math.sqrt(2))  # at Tu = Ts/2
    assert d.force_A.shape == (200 * SECTORS, 2)
    assert d.force_A.std() == pytest.approx(1e-4 * math.sqrt(2), rel=0.05)


def test_seeds_reproduce_bit_for_bit_and_each_source_draws_on_its_own():
    one, same = (Disturbances.nss(NssDisturbanceParams(), TIMING, 5000, 7) for _ in range(2))
    other = Disturbances.nss(NssDisturbanceParams(), TIMING, 5000, 8)
    louder = Disturbances.nss(NssDisturbanceParams(noise_gain=2.0), TIMING, 5000, 7)
    for name in ("runout_m", "flutter_m", "noise_m", "force_A"):
        np.testing.assert_array_equal(getattr(one, name), getattr(same, name))
        assert not np.array_equal(getattr(one, name), getattr(other, name))
    np.testing.assert_array_equal(louder.flutter_m, one.flutter_m)
    np.testing.assert_array_equal(louder.noise_m, 2.0 * one.noise_m)


def test_the_metric_recovers_a_known_per_sector_rro_and_white_nrro():
    rng = np.random.default_rng(5)
    revolutions, rro_sigma, nrro_sigma = 100, 0.04, 0.03
    rro = rng.normal(0.0, rro_sigma, SECTORS)
    rro -= rro.mean()
    sector = np.arange(revolutions * SECTORS) % SECTORS
    pes = 0.2 + rro[sector] + rng.normal(0.0, nrro_sigma, sector.size)
    m = pes_metrics(pes, sector, SECTORS)
    assert m.revolutions == revolutions
    assert m.rro_3sigma_track == pytest.approx(3 * rro.std(), rel=0.02)
    assert m.nrro_3sigma_track == pytest.approx(3 * nrro_sigma, rel=0.02)
    assert m.rpe_pp_track == pytest.approx(np.ptp(rro), abs=3 * nrro_sigma / math.sqrt(revolutions))
    assert m.pes_mean_track == pytest.approx(0.2, abs=1e-3)
    assert m.rro_significant and m.rro_p_value < 1e-12


def test_a_pes_without_repeatable_content_reports_an_insignificant_rro():
    sector = np.arange(100 * SECTORS) % SECTORS
    m = pes_metrics(np.random.default_rng(6).normal(0.0, 0.03, sector.size), sector, SECTORS)
    assert not m.rro_significant and m.rro_p_value > 0.01
    assert m.rro_f_statistic == pytest.approx(1.0, abs=0.3)
    with pytest.raises(ValueError, match="two whole revolutions"):
        pes_metrics(np.zeros(SECTORS), np.arange(SECTORS), SECTORS)


def test_the_delayed_hold_is_sampled_exactly():
    """A 10 µs delay in a 20 µs hold is the 10 µs sampled plant with one sample of delay."""
    plant = continuous_plant(VcmParams())
    coarse = sampled_plant(plant, 20e-6, 10e-6)
    fine = control.c2d(plant, 10e-6, method="zoh") * control.tf([1], [1, 0], 10e-6)
    u = np.random.default_rng(2).normal(size=40)
    y_coarse = control.forced_response(coarse, U=u).outputs
    y_fine = control.forced_response(fine, U=np.repeat(u, 2)).outputs[::2]
    np.testing.assert_allclose(y_coarse, y_fine, rtol=1e-9, atol=1e-12 * np.abs(y_fine).max())


def test_an_lti_controller_comes_as_a_transfer_function_a_state_space_or_a_tuple():
    ts = TIMING.sample_period_s
    gain = LtiController(control.tf([0.5], [1], ts))
    assert gain.step(0.2, 0) == pytest.approx(-0.1)  # u = C(z)·(−PES)
    tuple_form = LtiController(([[0.5]], [[1.0]], [[1.0]], [[0.0]], ts))
    assert [tuple_form.step(1.0, k) for k in range(3)] == pytest.approx([0.0, -1.0, -1.5])
    with pytest.raises(ParameterError, match="discrete"):
        LtiController(control.tf([1], [1, 1]))
    with pytest.raises(ParameterError, match="half"):
        LtiController(control.tf([1], [1], ts), control.tf([1], [1], ts))
    with pytest.raises(ParameterError, match="nss-pid"):
        load_controller("no-such", ControllerContext(TIMING))


def test_module_attr_names_a_factory_a_class_or_an_lti_system():
    context = ControllerContext(TIMING, sensed_servo_params())
    assert isinstance(load_controller("trum_ros.servo.plugins:nss_pid", context), LtiController)
    ptos = load_controller("trum_ros.servo.plugins:PtosController", context)
    assert ptos.servo.params.sample_rate_Hz == TIMING.sample_rate_Hz
    assert ptos.step(-0.5, 0) > 0.0  # head below the track: drive it up
    with pytest.raises(ParameterError, match="reset"):
        load_controller("trum_ros.servo.sectors:NSS", context)


def test_the_sensed_pes_may_be_quantised():
    targets = np.zeros(3 * SECTORS)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 1)
    r = run_sensed(VcmActuator(vcm_plant(VcmParams(), TIMING)), nss_pid(ControllerContext(TIMING)), TIMING, d,
                   targets, pes_quantum_track=1 / 64)
    np.testing.assert_allclose(r.pes_track * 64, np.round(r.pes_track * 64), atol=1e-9)
    assert np.max(np.abs(r.pes_track - r.true_error_track - d.noise_m / NSS_PITCH_M)) <= 1 / 128 + 1e-12


def test_a_controller_at_another_rate_is_refused():
    slow = LtiController(control.tf([1e-4], [1], 2 * TIMING.sample_period_s))
    targets = np.zeros(10)
    with pytest.raises(ValueError, match="runs at"):
        run_sensed(VcmActuator(vcm_plant(VcmParams(), TIMING)), slow, TIMING, Disturbances.none(TIMING, 10), targets)


def test_nss_pid_on_the_vcm_lands_in_the_benchmarks_evaluation_range():
    """example1/evperf.m plots the example's 30 cases on NRPE 3σ 7–10 % and RPEpp 10–14 % of
    track; 1000 revolutions, as the benchmark runs them."""
    run = run_benchmark(BenchmarkSetup(plant="vcm-nss", revolutions=1000))
    s = run.summary
    assert s["revolutions"] == 1000 and s["sample_rate_Hz"] == pytest.approx(26400.0)
    assert 7.0 <= s["nrpe_3sigma_percent"] <= 10.0
    assert 10.0 <= s["rpe_pp_percent"] <= 14.0
    assert s["rro_significant"]
    assert s["pes_3sigma_percent"] > s["true_error_3sigma_percent"]


def test_the_trum_settles_a_ten_track_seek_under_the_disturbances():
    motor = load_params(config_path("hdd_pull_spring.yaml"), ["solver.initial_spin_rad_s=0"])
    setup = BenchmarkSetup(plant="trum", seeks=[10.0], revolutions=3, motor=motor,
                           servo_params=sensed_servo_params(arm_length_m=motor.rotor.arm_length_m))
    run = run_benchmark(setup)
    seek = run.metrics.seeks[0]
    assert math.isfinite(seek.settle_write_s) and seek.settle_write_s < 3e-3
    r = run.record
    settled = r.t_s >= seek.start_s + seek.settle_write_s
    assert np.all(np.abs(r.true_error_track[settled]) <= 0.1) and settled.sum() > 2 * TIMING.sectors_per_revolution
    # the sensed PES is the true error plus the sensor noise, sample for sample
    noise = Disturbances.nss(setup.disturbance_params, TIMING, r.t_s.size, setup.seed).noise_m / TIMING.track_pitch_m
    np.testing.assert_allclose(r.pes_track - r.true_error_track, noise, atol=1e-12)
    s = run.summary
    assert s["pes_3sigma_percent"] > s["true_error_3sigma_percent"]
    assert s["pes_3sigma_percent"] ** 2 == pytest.approx(s["true_error_3sigma_percent"] ** 2 + 4.5 ** 2, rel=0.25)


def test_trum_servo_plant_prints_one_strict_json_object(capsys):
    assert main(["servo", "--plant", "vcm-nss", "--revolutions", "20", "--json", "--disturbance-gain",
                 "rro=0,flutter=0.5", "--seed", "3"]) == 0
    out = json.loads(capsys.readouterr().out, parse_constant=lambda name: pytest.fail(f"{name} in JSON"))
    for key in ("nrpe_3sigma_percent", "rpe_pp_percent", "pes_3sigma_percent", "true_error_3sigma_percent",
                "track_pitch_m", "sample_rate_Hz", "revolutions"):
        assert key in out
    assert out["revolutions"] == 20 and out["track_pitch_m"] == pytest.approx(254e-9)
    assert not out["rro_significant"]  # no runout: nothing repeats
    assert main(["servo", "--plant", "vcm-nss", "--revolutions", "3", "--json", "--disturbances", "none"]) == 0
    assert json.loads(capsys.readouterr().out)["pes_3sigma_percent"] == 0.0


def test_trum_servo_plant_rejects_a_bad_controller_in_one_line(capsys):
    assert main(["servo", "--plant", "vcm-nss", "--revolutions", "3", "--controller", "no_such_module:x"]) == 2
    err = capsys.readouterr().err
    assert "no_such_module" in err and err.count("\n") == 1
