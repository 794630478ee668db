"""One sensed benchmark run, end to end: a plant, a controller, the disturbances, the script
and the NSS figures (what ``trum servo --plant`` runs).

The plant is the TRUM model (``trum``: the averaged model, or the resolved one, with the motor's
parameters, u the effort) or the NSS benchmark's VCM (``vcm-nss``, u the coil current); the default
controller is the one designed for it (``ptos`` and ``nss-pid``); the disturbances are the
NSS benchmark's (:mod:`trum_ros.servo.disturbances`) or none.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import ModelParams, load_params
from trum_ros.servo.controller import DriveMap, ServoParams
from trum_ros.servo.disturbances import Disturbances, NssDisturbanceParams
from trum_ros.servo.loop import SERVO_MOTOR_OVERRIDES
from trum_ros.servo.plugins import Controller, ControllerContext, load_controller, sensed_servo_params
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import (SETTLE_S, SensedMetrics, SensedRecord, TrumActuator, VcmActuator,
                                        evaluate_sensed, run_sensed, script_targets, summary)
from trum_ros.servo.vcm_plant import VcmParams, vcm_plant

PLANTS = ("trum", "vcm-nss")
#: the TRUM plant's integrators: the averaged model (the compiled loop takes it) and the
#: resolved one (each servo sample through Python; ≈ 800× slower than real time), its check
MODELS = ("averaged", "resolved")
#: the controller each plant gets unless one is named
DEFAULT_CONTROLLER = {"trum": "ptos", "vcm-nss": "nss-pid"}
#: time on track 0 before the first seek, per plant: the TRUM's seek script starts at once
#: (as the true-state loop's); the benchmark's runs follow from the start, and the
#: :data:`SETTLE_S` before the evaluated revolutions are its dropped first 10 ms
LEAD_S = {"trum": 0.5e-3, "vcm-nss": 0.0}


@dataclass
class BenchmarkSetup:
    """Everything a sensed run is made of."""

    plant: str = "vcm-nss"
    model: str = "averaged"
    controller: str | None = None
    disturbances: bool = True
    timing: SectorTiming = field(default_factory=SectorTiming)
    disturbance_params: NssDisturbanceParams = field(default_factory=NssDisturbanceParams)
    vcm: VcmParams = field(default_factory=VcmParams)
    servo_params: ServoParams = field(default_factory=sensed_servo_params)
    motor: ModelParams | None = None
    seeks: Sequence[float] = ()
    dwell_s: float = 5e-3
    revolutions: int = 100
    seed: int = 1


@dataclass
class BenchmarkRun:
    """A run's samples, figures and flat summary."""

    record: SensedRecord
    metrics: SensedMetrics
    summary: dict


def setup_motor(setup: BenchmarkSetup) -> ModelParams:
    """The setup's motor, else the default one between the HDD's crash stops."""
    return setup.motor or load_params(None, list(SERVO_MOTOR_OVERRIDES))


def sample_aligned(motor: ModelParams, sample_rate_Hz: float) -> ModelParams:
    """``motor`` with its averaged output rate raised to the next whole multiple of the servo
    rate, so that an output sample lies on every servo sample's instant: the head is read
    from the model's last output sample, which on the default 500 kHz grid would lie up to
    2 µs before the instant, a read jitter repeating every 16.5 samples at 26.4 kHz (at
    22 mm/s a 44 nm pulse train at 1.6 kHz, and ≈ 1 µs more delay everywhere)."""
    rate = math.ceil(motor.averaged.output_rate_Hz / sample_rate_Hz - 1e-9) * sample_rate_Hz
    return dataclasses.replace(motor, averaged=dataclasses.replace(motor.averaged, output_rate_Hz=rate))


def make_actuator(setup: BenchmarkSetup):
    """The plant of ``setup`` at rest: a :class:`VcmActuator` or a :class:`TrumActuator`
    (the setup's model, the servo parameters' drive mode)."""
    if setup.plant == "vcm-nss":
        return VcmActuator(vcm_plant(setup.vcm, setup.timing))
    if setup.model not in MODELS:
        raise ParameterError(f"model {setup.model!r} is not one of {', '.join(MODELS)}")
    from trum_ros.model.averaged import AveragedStepper
    from trum_ros.model.resolved import ResolvedStepper

    motor = sample_aligned(setup_motor(setup), setup.timing.sample_rate_Hz)
    drive_map = DriveMap(setup.servo_params, motor.drive.frequency_Hz)
    stepper = (AveragedStepper if setup.model == "averaged" else ResolvedStepper)(motor)
    return TrumActuator(stepper, drive_map, setup.timing, setup.vcm.force_constant_N_A, motor.rotor.arm_length_m)


@dataclass
class PreparedRun:
    """What a run of a setup is made of before it runs: the controller, every sample's
    target, the first evaluated sample and the disturbances."""

    controller: Controller
    targets: np.ndarray
    follow_start: int
    disturbances: Disturbances


def prepare_benchmark(setup: BenchmarkSetup) -> PreparedRun:
    """The controller, script and disturbances of ``setup`` (what :func:`run_benchmark` and
    the servo node's sensed loop run).

    Raises
    ------
    ParameterError
        An unknown plant or controller.
    """
    if setup.plant not in PLANTS:
        raise ParameterError(f"plant {setup.plant!r} is not one of {', '.join(PLANTS)}")
    motor = setup_motor(setup)
    context = ControllerContext(setup.timing, setup.servo_params, motor.drive.frequency_Hz)
    controller = load_controller(setup.controller or DEFAULT_CONTROLLER[setup.plant], context)
    targets, follow_start = script_targets(setup.seeks, setup.timing, setup.dwell_s, setup.revolutions,
                                           LEAD_S[setup.plant])
    disturbances = (Disturbances.nss(setup.disturbance_params, setup.timing, targets.size, setup.seed)
                    if setup.disturbances else Disturbances.none(setup.timing, targets.size))
    return PreparedRun(controller, targets, follow_start, disturbances)


def run_benchmark(setup: BenchmarkSetup) -> BenchmarkRun:
    """Build the plant, controller and disturbances of ``setup``, run it, evaluate it.

    Raises
    ------
    ParameterError
        An unknown plant or controller.
    """
    run = prepare_benchmark(setup)
    record = run_sensed(make_actuator(setup), run.controller, setup.timing, run.disturbances, run.targets)
    metrics = evaluate_sensed(record, setup.timing, run.follow_start)
    return BenchmarkRun(record, metrics, summary(metrics, setup.timing))
