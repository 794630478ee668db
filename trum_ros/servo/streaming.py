"""The sensed loop without an end: a controller run against live targets a chunk at a time,
as the sim node runs it in its own loop (ros2_control's pattern: the controller where the
plant is integrated, topics for targets and telemetry).

Each chunk is a :class:`~trum_ros.servo.sensed_loop.SensedLoop` that goes on from the one
before (the controller not reset, the sector count and the seek detection continued), on
the same :class:`~trum_ros.servo.sensed_loop.TrumActuator`, with the disturbances drawn
from a :class:`~trum_ros.servo.disturbances.DisturbanceStream`. An LTI controller runs in
the compiled loop (:func:`~trum_ros.servo.inloop.run_trum`), any other one sample by
sample, so chunk after chunk gives what :func:`~trum_ros.servo.sensed_loop.run_sensed`
gives for the same targets and disturbances in one go.
"""

from __future__ import annotations

import numpy as np

from trum_ros.servo.disturbances import DisturbanceStream
from trum_ros.servo.plugins import Controller
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import SensedLoop, SensedRecord, TrumActuator, _compiles


class StreamingServo:
    """A controller in the loop of a TRUM actuator, run ``samples`` at a time.

    Parameters
    ----------
    actuator : the TRUM as the actuator (reset here: at rest, its head on track 0).
    controller : any :class:`~trum_ros.servo.plugins.Controller` (reset here).
    timing : sectors, rates, track pitch.
    disturbances : where each chunk's disturbances come from.
    pes_quantum_track : the sensed PES is rounded to this (0: not quantised).
    """

    def __init__(self, actuator: TrumActuator, controller: Controller, timing: SectorTiming,
                 disturbances: DisturbanceStream, pes_quantum_track: float = 0.0) -> None:
        self.actuator, self.controller, self.timing = actuator, controller, timing
        self.disturbances, self.pes_quantum_track = disturbances, pes_quantum_track
        self.target_track = 0.0
        self.samples = 0
        """Samples run so far."""
        self._last_target: float | None = None
        self._lti = None
        actuator.reset()
        controller.reset()

    def set_target(self, track: float) -> None:
        """The track to follow from the next sample on (a change is a seek)."""
        self.target_track = float(track)

    def run(self, samples: int) -> SensedRecord:
        """The next ``samples`` samples; returns their rows (times from the first sample on).

        Raises
        ------
        DivergenceError
            The model diverged (the loop stops; the samples run before it are counted).
        """
        loop = SensedLoop(self.controller, self.timing, self.disturbances.take(samples),
                          np.full(samples, self.target_track), self.pes_quantum_track,
                          first_sample=self.samples,
                          previous_target=self._last_target)
        try:
            if _compiles(self.actuator, loop):
                if self._lti is None:
                    self._lti = self.controller.lti_matrices()
                self.actuator.run_compiled(loop, self._lti)
            else:
                force = loop.disturbances.force_A
                for k in range(samples):
                    self.actuator.advance(loop.sample(self.actuator.position_m()), force[k])
        finally:
            self.samples += loop.samples
            self._last_target = self.target_track
        return loop.record()
