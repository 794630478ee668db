"""The FRF measurement: the multisine as specified, and on the NSS VCM (whose transfer
function is known) the measured plant and sensitivity equal the analytic ones, open and
closed loop, up to the Nyquist frequency."""

from __future__ import annotations

import control
import numpy as np
import pytest

from trum_ros.model.parameter import ParameterError
from trum_ros.servo.benchmark_run import BenchmarkSetup
from trum_ros.servo.frf import MultisineParams, errors_dB_deg, excited_lines, measure, multisine, response_of
from trum_ros.servo.frf_points import measure_point
from trum_ros.servo.plugins import ControllerContext, LtiController, nss_pid
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import VcmActuator
from trum_ros.servo.vcm_plant import VcmParams, vcm_plant, vcm_plant_held_over_sample

TIMING = SectorTiming()
#: 25.8 Hz lines; the VCM's 5 kHz mode (ζ = 0.001) rings for 32 ms: four periods (155 ms) of
#: transient before the two kept periods of each of two realizations (0.47 s simulated)
VCM_EXCITATION = MultisineParams(period_samples=1024, transient_periods=4, periods=2, realizations=2, rms=1e-3,
                                 lead_s=0.0)


def _pid(gain: float = 0.3) -> control.StateSpace:
    """The PID of the benchmark's example at Ts, without its notches at Ts/2: a single-rate
    controller (0.3 of its gain keeps the full-order VCM stable without the notches)."""
    pid = nss_pid(ControllerContext(TIMING)).main
    return control.ss(pid.a, pid.b, pid.c, pid.d, pid.dt) * gain


def _vcm() -> VcmActuator:
    return VcmActuator(vcm_plant(VcmParams(), TIMING))


def test_the_multisine_has_its_rms_its_lines_and_repeats_each_realization():
    params = MultisineParams(period_samples=256, f_min_Hz=500.0, f_max_Hz=5000.0, rms=2e-3, realizations=2,
                             transient_periods=1, periods=2, lead_s=1e-3)
    r, lines = multisine(params, TIMING)
    lead, n = params.lead_samples(TIMING), params.period_samples
    assert r.size == params.total_samples(TIMING) == lead + 2 * 3 * n
    assert np.all(r[:lead] == 0.0)
    first = r[lead:lead + 3 * n].reshape(3, n)
    np.testing.assert_allclose(first[0], first[2], atol=1e-15)
    assert np.sqrt(np.mean(first[0] ** 2)) == pytest.approx(2e-3)
    spectrum = np.abs(np.fft.rfft(first[0]))
    spacing = TIMING.sample_rate_Hz / n
    assert lines[0] * spacing >= 500.0 and lines[-1] * spacing <= 5000.0
    assert np.all(spectrum[np.setdiff1d(np.arange(spectrum.size), lines)] < 1e-12 * spectrum.max())
    np.testing.assert_allclose(spectrum[lines], spectrum[lines[0]])  # a flat amplitude spectrum
    assert not np.allclose(first[0], r[lead + 3 * n:lead + 4 * n])  # the next realization has other phases
    assert excited_lines(MultisineParams(period_samples=256, lines=10), TIMING.sample_rate_Hz).size <= 10
    with pytest.raises(ParameterError, match="no multisine line"):
        excited_lines(MultisineParams(period_samples=64, f_min_Hz=100.0, f_max_Hz=200.0), TIMING.sample_rate_Hz)


def test_the_vcm_open_loop_frf_is_the_benchmarks_transfer_function_up_to_nyquist():
    frf = measure(_vcm(), None, TIMING, VCM_EXCITATION)
    reference = response_of(vcm_plant_held_over_sample(VcmParams(), TIMING), frf.frequency_Hz)
    db, deg = errors_dB_deg(frf.plant, reference)
    assert frf.frequency_Hz[-1] > 0.99 * TIMING.sample_rate_Hz / 2
    assert np.max(np.abs(db)) < 1.0 and np.max(np.abs(deg)) < 5.0
    assert np.min(frf.coherence) > 0.9
    assert frf.sensitivity is None  # no loop, no sensitivity


def test_closed_loop_identification_gives_the_vcm_and_the_loops_sensitivity():
    controller = _pid()
    frf = measure(_vcm(), LtiController(controller), TIMING, VCM_EXCITATION)
    plant = vcm_plant_held_over_sample(VcmParams(), TIMING)
    db, deg = errors_dB_deg(frf.plant, response_of(plant, frf.frequency_Hz))
    assert np.max(np.abs(db)) < 1.0 and np.max(np.abs(deg)) < 5.0 and np.min(frf.coherence) > 0.9
    sensitivity = 1.0 / (1.0 + response_of(plant * controller / TIMING.track_pitch_m, frf.frequency_Hz))
    for s in (frf.sensitivity, measure(_vcm(), LtiController(controller), TIMING, VCM_EXCITATION, "pes").sensitivity):
        db, deg = errors_dB_deg(s, sensitivity)
        assert np.max(np.abs(db)) < 1.0 and np.max(np.abs(deg)) < 5.0
    low = frf.frequency_Hz < 100.0
    assert np.all(np.abs(frf.sensitivity[low]) < 0.5)  # the loop rejects the low frequencies


def test_a_multirate_controller_gives_the_sensitivity_at_the_pes_and_no_plant():
    setup = BenchmarkSetup(plant="vcm-nss", controller="nss-pid", disturbances=False)
    excitation = MultisineParams(period_samples=256, transient_periods=2, realizations=2, rms=0.05, lead_s=0.0)
    frf = measure_point(setup, "tracking", excitation, inject="pes")
    assert np.all(np.isnan(frf.plant))
    assert np.all(np.abs(frf.sensitivity[frf.frequency_Hz < 200.0]) < 0.3)  # the PID's low-frequency gain
    assert np.max(np.abs(frf.sensitivity)) < 3.0  # a stable loop, a finite peak
    with pytest.raises(ParameterError, match="multirate"):
        measure_point(setup, "tracking", excitation, inject="u")
    with pytest.raises(ParameterError, match="controller in the loop"):
        measure_point(setup, "held", excitation, inject="pes")
