"""How fast the sensed loop runs: simulated seconds per wall second, and where the time goes.

Track following on track 0 under the NSS disturbances at the timing's rate (the benchmark's
220 sectors at 7200 rpm: 26.4 kHz, output at Ts/2, 10 µs delay) with an LTI controller
(``nss-pid`` on the VCM, ``trum-pi`` on the TRUM's averaged model), run by
:func:`~trum_ros.servo.sensed_loop.run_sensed` in the compiled loop. The cost per sample is
split by running the parts alone: the disturbances' generation, the plant replaying the
run's u open loop (the model, with reading the head), the controller over the run's PES;
the rest of the run's time is the loop's bookkeeping (set-up, sensing, records). Each figure
is given per wall second and per CPU second of this process (``time.process_time``), which
a host shared with other work does not dilute.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trum_ros.model.params import ModelParams
from trum_ros.servo import inloop
from trum_ros.servo.controller import DriveMap
from trum_ros.servo.disturbances import Disturbances, NssDisturbanceParams
from trum_ros.servo.plugins import ControllerContext, load_controller, sensed_servo_params
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import SensedLoop, TrumActuator, VcmActuator, run_sensed
from trum_ros.servo.vcm_plant import VcmParams, vcm_plant

#: the controller each plant is timed with
CONTROLLERS = {"vcm": "nss-pid", "trum": "trum-pi"}


@dataclass
class Clock:
    """Wall and CPU seconds of one part."""

    wall_s: float = 0.0
    cpu_s: float = 0.0

    def time(self, call: Callable[[], object]) -> object:
        """Run ``call``, adding its seconds."""
        wall, cpu = time.perf_counter(), time.process_time()
        result = call()
        self.wall_s += time.perf_counter() - wall
        self.cpu_s += time.process_time() - cpu
        return result


def fastest(call: Callable[[], object], repeats: int) -> tuple[Clock, object]:
    """The clock of the fastest of ``repeats`` runs of ``call`` (by CPU seconds: other work
    on the host only slows a run down) and that run's result."""
    best, result = None, None
    for _ in range(repeats):
        clock = Clock()
        outcome = clock.time(call)
        if best is None or clock.cpu_s < best.cpu_s:
            best, result = clock, outcome
    return best, result


@dataclass
class LoopSpeed:
    """One plant's figures: simulated seconds, the run's and each part's clocks, and the
    per-sample loop in Python (the same controller object called once per sample) over
    ``python_samples``; on the TRUM the CPU seconds of one evaluation of the averaged
    model's right-hand side, the unit its cost comes in."""

    plant: str
    controller: str
    samples: int
    simulated_s: float
    run: Clock
    disturbances: Clock
    model: Clock
    control: Clock
    python_samples: int
    python: Clock
    evaluation_cpu_s: float | None = None

    def as_dict(self) -> dict:
        """Real-time factors (simulated s per wall s and per CPU s) of the loop with its
        disturbances generated ahead, and with their generation; µs per sample of each part."""
        n = self.samples
        bookkeeping = Clock(self.run.wall_s - self.model.wall_s - self.control.wall_s,
                            self.run.cpu_s - self.model.cpu_s - self.control.cpu_s)
        parts = {"model": self.model, "controller": self.control, "disturbances": self.disturbances,
                 "bookkeeping": bookkeeping}
        python_rtf = (self.python_samples / self.samples * self.simulated_s / self.python.wall_s
                      if self.python_samples else None)
        return {"plant": self.plant, "controller": self.controller, "samples": n, "simulated_s": self.simulated_s,
                "rtf": self.simulated_s / self.run.wall_s, "cpu_rtf": self.simulated_s / self.run.cpu_s,
                "rtf_with_disturbances": self.simulated_s / (self.run.wall_s + self.disturbances.wall_s),
                "cpu_rtf_with_disturbances": self.simulated_s / (self.run.cpu_s + self.disturbances.cpu_s),
                "us_per_sample_wall": {k: 1e6 * c.wall_s / n for k, c in parts.items()},
                "us_per_sample_cpu": {k: 1e6 * c.cpu_s / n for k, c in parts.items()},
                "python_path_samples": self.python_samples, "python_path_rtf": python_rtf,
                "model_evaluation_us_cpu": None if self.evaluation_cpu_s is None else 1e6 * self.evaluation_cpu_s,
                "model_evaluations_per_sample": (None if self.evaluation_cpu_s is None else
                                                 self.model.cpu_s / n / self.evaluation_cpu_s)}


def plant_and_controller(plant: str, timing: SectorTiming, motor: ModelParams):
    """The actuator of ``plant`` (``vcm`` or ``trum``, from rest) and its LTI controller (:data:`CONTROLLERS`)."""
    context = ControllerContext(timing, sensed_servo_params(), motor.drive.frequency_Hz)
    controller = load_controller(CONTROLLERS[plant], context)
    if plant == "vcm":
        return VcmActuator(vcm_plant(VcmParams(), timing)), controller
    from trum_ros.model.averaged import AveragedStepper

    return TrumActuator(AveragedStepper(motor), DriveMap(context.servo_params, motor.drive.frequency_Hz), timing,
                        VcmParams().force_constant_N_A, motor.rotor.arm_length_m), controller


def loop_speed(plant: str, revolutions: int, python_revolutions: int, motor: ModelParams | None = None,
               seed: int = 1, repeats: int = 1) -> LoopSpeed:
    """Time ``revolutions`` of track following on ``plant`` (``vcm`` or ``trum``), its parts,
    and ``python_revolutions`` of the per-sample loop (0: not timed), each the fastest of
    ``repeats`` runs."""
    timing = SectorTiming()
    actuator, controller = plant_and_controller(plant, timing, motor or ModelParams())
    n = revolutions * timing.sectors_per_revolution
    targets = np.zeros(n)
    disturbances_clock, d = fastest(lambda: Disturbances.nss(NssDisturbanceParams(), timing, n, seed), repeats)
    warm_up_loop(actuator, controller, timing, d)
    run_clock, record = fastest(lambda: run_sensed(actuator, controller, timing, d, targets), repeats)

    def replay() -> None:  # the plant alone: the run's u replayed open loop
        actuator.reset()
        loop = SensedLoop(controller, timing, d, targets)
        loop.u[:] = record.u
        actuator.run_compiled(loop, controller.lti_matrices(), open_loop=True)

    def control() -> None:  # the controller alone, over the run's PES
        controller.reset()
        inloop.run_controller(record.pes_track, *controller.lti_matrices().args(), np.empty_like(record.u))

    model_clock, control_clock = fastest(replay, repeats)[0], fastest(control, repeats)[0]
    m = python_revolutions * timing.sectors_per_revolution
    python_clock = fastest(lambda: run_sensed(actuator, controller, timing, d, targets[:m], compiled=False),
                           repeats if m else 0)[0] or Clock()
    evaluation = None if plant == "vcm" else _evaluation_cpu_s(actuator.stepper)
    return LoopSpeed(plant, CONTROLLERS[plant], n, n * timing.sample_period_s, run_clock, disturbances_clock,
                     model_clock, control_clock, m, python_clock, evaluation)


def _evaluation_cpu_s(stepper, repeats: int = 200) -> float:
    """CPU seconds of one evaluation of the averaged model's right-hand side at the stepper's state."""
    from trum_ros.model.averaged.contact import rhs_averaged

    f, aux, stiff = stepper._f0.copy(), stepper._aux0.copy(), stepper._stiff0.copy()
    args = (stepper.state.copy(), stepper.system.packed, stepper.system.nodes.table, stepper.gauss_x, stepper.gauss_w,
            f, aux, stiff)
    clock = Clock()
    clock.time(lambda: [rhs_averaged(*args) for _ in range(repeats)])
    return clock.cpu_s / repeats


def warm_up_loop(actuator, controller, timing: SectorTiming, disturbances: Disturbances) -> None:
    """Two samples of every kernel a run of ``controller`` (an LTI controller) on
    ``actuator`` calls: the closed loop, the plant replayed open loop, the controller alone."""
    record = run_sensed(actuator, controller, timing, disturbances, np.zeros(2))
    actuator.reset()
    replay = SensedLoop(controller, timing, disturbances, np.zeros(2))
    replay.u[:] = record.u
    actuator.run_compiled(replay, controller.lti_matrices(), open_loop=True)
    inloop.run_controller(record.pes_track, *controller.lti_matrices().args(), np.empty_like(record.u))
