"""Controllers of the sensed loop: what they see, what they give, and the built-in ones.

A controller sees only the sensed PES (head − track, in tracks, noise included) and the
servo sector of each sample; it returns the actuator's input u: one value per sample, or
one per half sample with the multirate output (:class:`~trum_ros.servo.sectors.SectorTiming`).
u is ampere of coil current on the VCM and the effort u ∈ [−1, 1] on the TRUM, which
:class:`~trum_ros.servo.controller.DriveMap` turns into the drive (amplitude, phase or
frequency mode). Two kinds plug in:

* any object with ``reset()`` and ``step(pes_track, sector) -> u``, and optionally
  ``seek(offset_track)``, told when the target moves by ``offset_track`` (the PES jumps by
  −offset: a controller that differences the PES keeps its speed);
* a discrete LTI controller (:class:`LtiController`): A, B, C, D at Ts from the error
  −PES to u, given as a python-control ``StateSpace`` / ``TransferFunction`` with its
  ``dt`` or as a tuple (A, B, C, D, dt), and optionally a filter at Ts/2 on its held output.

Built-ins (:data:`BUILTINS`, ``trum servo --controller NAME``): ``nss-pid``, the NSS
benchmark's example (:func:`nss_pid`, for the VCM), and ``ptos``, the project's seek and
track-following law (:class:`PtosController`, for the TRUM). ``module:attr`` names an
object, an LTI system or a factory taking a :class:`ControllerContext`.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import control
import numpy as np

from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import ModelParams
from trum_ros.servo.controller import ServoParams, TrackServo
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.speed_estimator import AlphaBetaSpeed, SpeedEstimatorParams


@runtime_checkable
class Controller(Protocol):
    """What the sensed loop calls once per sample."""

    def reset(self) -> None:
        """Back to the initial state."""

    def step(self, pes_track: float, sector: int) -> float | np.ndarray:
        """u for the next sample (or the two halves of it)."""


@dataclass
class ControllerContext:
    """What a controller factory may need: the timing, the PES's track pitch, and for the
    TRUM its servo parameters and drive frequency."""

    timing: SectorTiming
    servo_params: ServoParams = field(default_factory=ServoParams)
    drive_frequency_Hz: float = field(default_factory=lambda: ModelParams().drive.frequency_Hz)


class _Discrete:
    """One discrete SISO state space stepped sample by sample."""

    def __init__(self, system, name: str) -> None:
        if isinstance(system, tuple):
            *abcd, dt = system
            system = control.ss(*abcd, dt)
        if not isinstance(system, control.LTI) or not system.isdtime(strict=True):
            raise ParameterError(f"{name}: a discrete python-control system (dt > 0) or (A, B, C, D, dt) is needed")
        ss = control.ss(system)
        if ss.ninputs != 1 or ss.noutputs != 1:
            raise ParameterError(f"{name}: one input and one output are needed, got {ss.ninputs}×{ss.noutputs}")
        self.a, self.b, self.c = np.asarray(ss.A), np.asarray(ss.B)[:, 0], np.asarray(ss.C)[0]
        self.d, self.dt = float(np.asarray(ss.D)[0, 0]), float(ss.dt)
        self.x = np.zeros(self.a.shape[0])

    def reset(self) -> None:
        self.x[:] = 0.0

    def step(self, value: float) -> float:
        out = float(self.c @ self.x) + self.d * value
        self.x = self.a @ self.x + self.b * value
        return out


class LtiController:
    """A discrete LTI controller: u = C(z)·(−PES) at Ts, and with ``output_filter`` that
    filter at Ts/2 on the held output (two values per sample).

    Parameters
    ----------
    system : at Ts, from the error −PES (tracks) to u.
    output_filter : optional, at Ts/2.
    """

    def __init__(self, system, output_filter=None) -> None:
        self.main = _Discrete(system, "controller")
        self.filter = None if output_filter is None else _Discrete(output_filter, "output filter")
        if self.filter is not None and not np.isclose(self.filter.dt, self.main.dt / 2.0, rtol=1e-9):
            raise ParameterError(f"the output filter's dt {self.filter.dt:g} s must be half the controller's "
                                 f"{self.main.dt:g} s")

    @property
    def sample_period_s(self) -> float:
        """The controller's Ts (the loop checks it against its timing)."""
        return self.main.dt

    def reset(self) -> None:
        self.main.reset()
        if self.filter is not None:
            self.filter.reset()

    def step(self, pes_track: float, sector: int) -> float | np.ndarray:
        u = self.main.step(-pes_track)
        if self.filter is None:
            return u
        return np.array([self.filter.step(u), self.filter.step(u)])


def nss_pid(context: ControllerContext) -> LtiController:
    """The NSS benchmark's example (example1/followdemo.m, H. Uchida): PID at Ts, then
    four notch filters (4.1, 5, 8.2, 12.3 kHz) at Ts/2; for the VCM at 220 sectors, 7200 rpm."""
    ts = context.timing.sample_period_s
    notches = [([[1.606, -0.8177], [1, 0]], [[0.935], [0]], [[-0.1059, 0.1206]], 0.935),
               ([[1.533, -0.8506], [1, 0]], [[0.9308], [0]], [[-0.1097, 0.1333]], 0.9308),
               ([[0.8627, -0.4936], [1, 0]], [[0.7434], [0]], [[-0.2204, 0.4382]], 0.7434),
               ([[0.2247, -0.4117], [1, 0]], [[0.6945], [0]], [[0.01887, 0.5033]], 0.6945)]
    notch = np.prod([control.ss(*abcd, ts / 2.0) for abcd in notches])
    p, i, d = 2.0, 0.05, 70.0
    pid = control.tf(np.polyadd(np.polyadd(p * np.array([1, -1, 0]), i * np.array([0, 1, 0])),
                                d * np.array([1, -2, 1])), [1, -1, 0], ts) / 1.665e3
    return LtiController(pid, notch)


#: the PTOS gains on the sensed PES, over :class:`ServoParams`' defaults: measured on a
#: 10-track seek (254 nm tracks, NSS disturbances, estimate at 4 kHz): speed feedback 4
#: overshoots by 0.1 track but the ±10 % band is not held (PES 3σ 10 %); 0 overshoots by
#: 2 tracks; 1 settles in 1.1 ms (overshoot 1 track) and follows at 7 % 3σ
SENSED_GAINS = {"source_speed_feedback": 1.0}


def sensed_servo_params(**overrides) -> ServoParams:
    """:class:`ServoParams` for the PTOS on the sensed PES: :data:`SENSED_GAINS`, then ``overrides``."""
    return ServoParams(**{**SENSED_GAINS, **overrides})


class PtosController:
    """The project's PTOS seek / track-following law (:class:`TrackServo`) on the sensed
    PES: the speed it needs comes from the PES (:class:`AlphaBetaSpeed`), the position is
    the PES plus the targets it was told of; u is the TRUM's effort.

    The servo's tracks are its ``track_pitch_m``'s (the speed maps' 75 nm): the PES, in the
    run's tracks, is rescaled to them. Its rate is the timing's. Give it
    :data:`SENSED_GAINS` (:func:`sensed_servo_params`): the speed feedback of 4 that the
    true speed allows rings on the estimate.
    """

    def __init__(self, context: ControllerContext, estimator: SpeedEstimatorParams | None = None) -> None:
        self.servo_params = dataclasses.replace(context.servo_params, sample_rate_Hz=context.timing.sample_rate_Hz)
        self.scale = context.timing.track_pitch_m / context.servo_params.track_pitch_m
        self.drive_frequency_Hz = context.drive_frequency_Hz
        self.estimator = AlphaBetaSpeed(estimator or SpeedEstimatorParams(), context.timing.sample_period_s)
        self.reset()

    def reset(self) -> None:
        self.servo = TrackServo(self.servo_params, self.drive_frequency_Hz)
        self.estimator.reset()

    def seek(self, offset_track: float) -> None:
        self.estimator.shift(-offset_track * self.scale)

    def step(self, pes_track: float, sector: int) -> float:
        pes = pes_track * self.scale
        speed = self.estimator.update(pes)
        return self.servo.effort(-pes, speed)


#: controller factories by name
BUILTINS: dict[str, Callable[[ControllerContext], Controller]] = {"nss-pid": nss_pid, "ptos": PtosController}


def load_controller(spec: str, context: ControllerContext) -> Controller:
    """A built-in by name, or ``module:attr``: a controller object, an LTI system, or a
    factory called with ``context`` that returns one of those.

    Raises
    ------
    ParameterError
        An unknown name, a module or attribute that does not import, or an object that is
        none of these.
    """
    if spec in BUILTINS:
        return BUILTINS[spec](context)
    module_name, sep, attr = spec.partition(":")
    if not sep:
        raise ParameterError(f"controller {spec!r}: one of {', '.join(BUILTINS)} or module:attr")
    try:
        obj = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise ParameterError(f"controller {spec!r}: {err}") from None
    if isinstance(obj, type) or (callable(obj) and not isinstance(obj, (Controller, control.LTI))):
        obj = obj(context)
    if isinstance(obj, control.LTI):
        obj = LtiController(obj)
    if not isinstance(obj, Controller):
        raise ParameterError(f"controller {spec!r} has no reset() and step(pes_track, sector)")
    return obj
