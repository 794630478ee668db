"""The compiled sensed loop (trum_ros.servo.inloop) against the loop that calls the
controller object once per sample: the same PES, u and true error for the same LTI
controller, disturbances and seed, on the VCM and on the TRUM's averaged model."""

from __future__ import annotations

import control
import numpy as np
import pytest

from trum_ros.model.api import DivergenceError
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import ModelParams, load_params
from trum_ros.servo.controller import DriveMap
from trum_ros.servo import inloop
from trum_ros.servo.disturbances import Disturbances, NssDisturbanceParams
from trum_ros.servo.plugins import (ControllerContext, LtiController, load_controller, nss_pid,
                                    sensed_servo_params, trum_pi)
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import SensedLoop, TrumActuator, VcmActuator, run_sensed
from trum_ros.servo.vcm_plant import VcmParams, vcm_plant

TIMING = SectorTiming()


def _targets(samples: int, step_at: int, tracks: float) -> np.ndarray:
    targets = np.zeros(samples)
    targets[step_at:] = tracks
    return targets


def _assert_same(fast, slow) -> None:
    scale = np.abs(slow.pes_track).max()
    np.testing.assert_allclose(fast.pes_track, slow.pes_track, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fast.true_error_track, slow.true_error_track, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fast.u, slow.u, rtol=0, atol=1e-12 * np.abs(slow.u).max())


@pytest.mark.parametrize("quantum", [0.0, 1 / 64])
def test_the_compiled_loop_gives_the_vcm_the_same_pes(quantum):
    targets = _targets(3 * 220, 300, 2.0)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 5)
    actuator, controller = VcmActuator(vcm_plant(VcmParams(), TIMING)), nss_pid(ControllerContext(TIMING))
    slow = run_sensed(actuator, controller, TIMING, d, targets, quantum, compiled=False)
    fast = run_sensed(actuator, controller, TIMING, d, targets, quantum)
    _assert_same(fast, slow)
    assert np.abs(slow.pes_track[-100:]).max() < 0.3  # it follows the new track: a loop that can fail
    # the controller's and the plant's states end where the slow loop left them
    slow_x = actuator.x.copy()
    run_sensed(actuator, controller, TIMING, d, targets, quantum, compiled=False)
    np.testing.assert_allclose(actuator.x, slow_x, rtol=1e-12, atol=1e-20)


def test_without_the_output_filter_one_value_is_held_over_both_halves():
    ts = TIMING.sample_period_s
    controller = LtiController(control.tf([1e-3, -0.9e-3], [1.0, -0.5], ts))
    targets = _targets(220, 50, 1.0)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 2)
    actuator = VcmActuator(vcm_plant(VcmParams(), TIMING))
    fast = run_sensed(actuator, controller, TIMING, d, targets)
    _assert_same(fast, run_sensed(actuator, controller, TIMING, d, targets, compiled=False))
    np.testing.assert_array_equal(fast.u[:, 0], fast.u[:, 1])


def test_the_compiled_loop_gives_the_trum_the_same_pes():
    motor = ModelParams()
    context = ControllerContext(TIMING, sensed_servo_params(), motor.drive.frequency_Hz)
    controller = load_controller("trum-pi", context)
    targets = _targets(160, 40, 1.0)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 3)
    actuator = TrumActuator(AveragedStepper(motor), DriveMap(context.servo_params, motor.drive.frequency_Hz), TIMING,
                            VcmParams().force_constant_N_A, motor.rotor.arm_length_m)
    slow = run_sensed(actuator, controller, TIMING, d, targets, compiled=False)
    slow_state = actuator.stepper.state.copy()
    fast = run_sensed(actuator, controller, TIMING, d, targets)
    _assert_same(fast, slow)
    np.testing.assert_allclose(actuator.stepper.state, slow_state, rtol=1e-9, atol=1e-15)
    assert slow.true_error_track[-1] > -0.9  # the head has moved towards the new track


def test_trum_pi_needs_a_speed_map():
    context = ControllerContext(TIMING, sensed_servo_params(drive_mode="phase"))
    with pytest.raises(ParameterError, match="speed-source"):
        trum_pi(context)


def test_replaying_the_runs_u_open_loop_retraces_its_pes():
    """What ``trum bench servo`` times as the plant's cost is the run's own trajectory."""
    targets = _targets(2 * 220, 100, 1.0)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 4)
    actuator, controller = VcmActuator(vcm_plant(VcmParams(), TIMING)), nss_pid(ControllerContext(TIMING))
    closed = run_sensed(actuator, controller, TIMING, d, targets)
    actuator.reset()
    replay = SensedLoop(controller, TIMING, d, targets)
    replay.u[:] = closed.u
    actuator.run_compiled(replay, controller.lti_matrices(), open_loop=True)
    np.testing.assert_array_equal(replay.record().pes_track, closed.pes_track)


def test_a_diverging_trum_stops_the_compiled_loop_with_the_models_error():
    motor = ModelParams()
    context = ControllerContext(TIMING, sensed_servo_params(), motor.drive.frequency_Hz)
    actuator = TrumActuator(AveragedStepper(motor), DriveMap(context.servo_params, motor.drive.frequency_Hz), TIMING,
                            VcmParams().force_constant_N_A, motor.rotor.arm_length_m)
    targets = _targets(20, 0, 1.0)
    # bounds the rotor's lateral offset leaves at once under a full drive
    actuator.stepper._limits = np.array([1.0, 1e-12, 1.0])
    with pytest.raises(DivergenceError, match="averaged integration diverged"):
        run_sensed(actuator, load_controller("trum-pi", context), TIMING, Disturbances.none(TIMING, targets.size),
                   targets)


def test_a_hold_of_many_steps_grows_the_step_rows_and_stays_the_same():
    """0.1 µs steps: each 10 µs interval takes 100 steps, past the compiled loop's first 64 rows."""
    motor = load_params(None, ["averaged.time_step_s=1e-7", "averaged.quiet_time_step_s=1e-7"])
    context = ControllerContext(TIMING, sensed_servo_params(), motor.drive.frequency_Hz)
    controller = load_controller("trum-pi", context)
    actuator = TrumActuator(AveragedStepper(motor), DriveMap(context.servo_params, motor.drive.frequency_Hz), TIMING,
                            VcmParams().force_constant_N_A, motor.rotor.arm_length_m)
    targets = _targets(4, 0, 1.0)
    d = Disturbances.nss(NssDisturbanceParams(), TIMING, targets.size, 3)
    slow = run_sensed(actuator, controller, TIMING, d, targets, compiled=False)
    _assert_same(run_sensed(actuator, controller, TIMING, d, targets), slow)


@pytest.mark.parametrize("holds", [1, 2, 3])
def test_a_state_space_over_a_whole_sample_is_its_holds_one_by_one(holds):
    """over_holds and filter_over_sample (the compiled loop's one product per sample) against
    the steps one hold at a time: the plant's values differ per hold, the filter's one is held."""
    rng = np.random.default_rng(holds)
    a, b, c, d = 0.5 * rng.normal(size=(5, 5)), rng.normal(size=5), rng.normal(size=5), 0.7
    x, values = rng.normal(size=5), rng.normal(size=holds)
    a_h, g = inloop.over_holds(a, b, holds)
    stepped, outputs = x.copy(), []
    for v in values:
        stepped = a @ stepped + b * v
    np.testing.assert_allclose(a_h @ x + g.T @ values, stepped, rtol=1e-12)
    rows, columns, entries, gain, output_rows, output_values = inloop.filter_over_sample(a, b, c, d, holds)
    a_dense = np.zeros_like(a)
    for i in range(5):
        a_dense[i, columns[rows[i]:rows[i + 1]]] = entries[rows[i]:rows[i + 1]]
    stepped = x.copy()
    for _ in range(holds):
        outputs.append(c @ stepped + d * values[0])
        stepped = a @ stepped + b * values[0]
    np.testing.assert_allclose(output_rows @ x + output_values * values[0], outputs, rtol=1e-12)
    np.testing.assert_allclose(a_dense @ x + gain * values[0], stepped, rtol=1e-12)
