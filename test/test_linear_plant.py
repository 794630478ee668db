"""The linear plant: the fit recovers a known model, the export round-trips, and the TRUM
model shipped in the package predicts a fresh measurement of the TRUM at its amplitude (and
not at a hundred times more, where stick–slip has changed the plant)."""

from __future__ import annotations

import dataclasses
from importlib import resources

import control
import numpy as np
import pytest

from trum_ros.model.params import ModelParams
from trum_ros.servo.benchmark_run import BenchmarkSetup
from trum_ros.servo.controller import ServoParams
from trum_ros.servo.frf import FrequencyResponse, MultisineParams, errors_dB_deg, response_of
from trum_ros.servo.frf_points import measure_point
from trum_ros.servo.linear_plant import LinearPlant, fit_lowest, fit_transfer_function
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.speed_map import speed_map_at

TIMING = SectorTiming()
DT = TIMING.sample_period_s
#: a speed source behind a lag and a delay, in the module's form (one integrator)
KNOWN = control.tf([0.0, 2e-6, 1.5e-5, 3e-6], np.convolve([1.0, -1.0], [1.0, -0.7, 0.0]), DT)
#: the CI measurement: 103 Hz lines, three realizations, 60 ms of servo time
TRUM_EXCITATION = MultisineParams(period_samples=256, realizations=3)


def _shipped() -> LinearPlant:
    with resources.as_file(resources.files("trum_ros.servo").joinpath("data/trum_linear_plant.json")) as path:
        return LinearPlant.load(path)


def test_the_fit_recovers_a_known_discrete_plant():
    f = np.linspace(50.0, 13000.0, 120)
    fitted = fit_transfer_function(f, response_of(KNOWN, f), DT, poles=2, zeros=2, integrators=1)
    db, deg = errors_dB_deg(response_of(fitted, f), response_of(KNOWN, f))
    assert np.max(np.abs(db)) < 1e-6 and np.max(np.abs(deg)) < 1e-5
    chosen = fit_lowest(FrequencyResponse(f, response_of(KNOWN, f), np.ones(f.size)), DT, integrators=1,
                        tolerance_dB=0.01, tolerance_deg=0.05)
    assert (chosen.poles, chosen.zeros) == (1, 2)  # the lowest order that is exact: the pole at 0 is not needed
    assert chosen.valid["fit_error_dB"] < 0.01


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_the_exported_plant_round_trips_as_arrays_and_as_a_python_control_system(tmp_path, suffix):
    f = np.geomspace(50.0, 13000.0, 40)
    plant = LinearPlant.of(KNOWN, 2, 2, 1, {"excitation_rms_u": 1e-5})
    loaded = LinearPlant.load(plant.save(tmp_path / f"plant{suffix}"))
    assert isinstance(loaded.system(), control.StateSpace) and loaded.system().dt == DT
    np.testing.assert_allclose(loaded.response(f), response_of(KNOWN, f), rtol=1e-9)
    assert loaded.valid == {"excitation_rms_u": 1e-5}


@pytest.fixture(scope="module")
def trum_held():
    """The TRUM held by friction, measured at the shipped model's amplitude and at 100× it."""
    rms = _shipped().valid["excitation_rms_u"]
    setup = BenchmarkSetup(plant="trum", disturbances=False)
    return {scale: measure_point(setup, "held", dataclasses.replace(TRUM_EXCITATION, rms=scale * rms))
            for scale in (1, 100)}


def test_the_shipped_linear_trum_predicts_its_measured_frf(trum_held):
    model, frf = _shipped(), trum_held[1]
    band = frf.band(0.9)
    assert np.mean(band) > 0.9  # nearly every line up to Nyquist is coherent at this amplitude
    db, deg = errors_dB_deg(frf.plant[band], model.response(frf.frequency_Hz[band]))
    assert np.max(np.abs(db)) < 2.0 and np.max(np.abs(deg)) < 10.0
    assert isinstance(model.system(), control.StateSpace) and model.system().dt == pytest.approx(DT)


def test_the_trum_held_by_friction_is_a_speed_source_at_the_speed_maps_gain(trum_held):
    frf = trum_held[1]
    low = frf.frequency_Hz < 500.0
    # u is a fraction of the amplitude map's fastest speed: x = v/(jω), v = u·top speed
    top_speed = speed_map_at("amplitude", ModelParams().drive.frequency_Hz).top_speed_track_s
    top_m_s = top_speed * ServoParams().track_pitch_m
    speed_gain = np.abs(frf.plant[low]) * 2 * np.pi * frf.frequency_Hz[low]
    assert np.all(np.abs(20 * np.log10(speed_gain / top_m_s)) < 1.5)


def test_at_a_hundred_times_the_amplitude_the_plant_has_moved_from_the_model(trum_held):
    model, frf = _shipped(), trum_held[100]
    band = frf.band(0.9)
    db, _ = errors_dB_deg(frf.plant[band], model.response(frf.frequency_Hz[band]))
    assert np.max(np.abs(db)) > 2.0  # stick–slip: the model holds only about its amplitude
