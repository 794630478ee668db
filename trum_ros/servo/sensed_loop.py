"""The servo loop as a drive runs it: the controller sees only the sensed PES.

Each sample k (sector k mod S) the head's position relative to the track is read: the
actuator's head position minus the target, plus the runout and the flutter (they add to the
PES as in the NSS benchmark's model, ``SimTrackFollowing.mdl``); the sensed PES adds the
sensor noise (and is optionally quantised). The controller gets the sensed PES and the
sector and returns u, held over the sample (or each half of it); the force disturbance
adds to u at the actuator's input. The true head error is recorded beside the PES.

Two actuators take u: :class:`VcmActuator`, the NSS benchmark's VCM
(:mod:`trum_ros.servo.vcm_plant`), u in ampere; and :class:`TrumActuator`, the TRUM
model (an averaged or resolved stepper), u the effort that
:class:`~trum_ros.servo.controller.DriveMap` turns into its drive, the force disturbance
the torque Kf·i·arm on its load input (``LoadCommand.torque_z_Nm``). Both honour the
timing's computation delay: the previous output acts for the first ``computation_delay_s``
of each hold period (on the VCM inside its sampled plant).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from trum_ros.model.api import DivergenceError, LoadCommand
from trum_ros.model.averaged.rosenbrock import STEP_FLOOR_S
from trum_ros.model.divergence import divergence_message
from trum_ros.model.layout import P_H_COM
from trum_ros.servo import inloop
from trum_ros.servo.controller import DriveMap, head_angle_rad
from trum_ros.servo.disturbances import Disturbances, force_torque_Nm
from trum_ros.servo.loop import seek_script
from trum_ros.servo.metrics import SeekMetrics, seek_metrics
from trum_ros.servo.pes_metric import FollowingMetrics, pes_metrics
from trum_ros.servo.plugins import Controller
from trum_ros.servo.sectors import SectorTiming

#: the NSS benchmark drops the first 10 ms of each run (evperf.m); here also after each seek
SETTLE_S = 10e-3


class VcmActuator:
    """The sampled VCM (:func:`~trum_ros.servo.vcm_plant.vcm_plant`): coil current in,
    head position (m) out."""

    def __init__(self, plant: control.StateSpace) -> None:
        self.a, self.b = np.asarray(plant.A), np.asarray(plant.B)[:, 0]
        self.c = np.asarray(plant.C)[0]
        self.hold_s = float(plant.dt)
        self.reset()

    def reset(self) -> None:
        """At rest on track 0."""
        self.x = np.zeros(self.a.shape[0])

    def position_m(self) -> float:
        """Head position now."""
        return float(self.c @ self.x)

    def advance(self, u: np.ndarray, force_A: np.ndarray) -> None:
        """One sample: each output value (plus the force disturbance) over a hold period."""
        for value in np.asarray(u, dtype=float) + force_A:
            self.x = self.a @ self.x + self.b * value

    def run_compiled(self, loop: SensedLoop, lti: inloop.LtiMatrices, open_loop: bool = False) -> None:
        """Every remaining sample of ``loop`` in the compiled loop (:func:`~trum_ros.servo.inloop.run_vcm`)
        with the LTI controller ``lti``; with ``open_loop`` the loop's u is replayed instead."""
        force = np.ascontiguousarray(loop.disturbances.force_A[loop.samples:loop.targets.size])
        a_sample, g = inloop.over_holds(self.a, self.b, force.shape[1])
        targets, runout, flutter, noise, pitch, quantum = loop.remaining_inputs()
        inloop.run_vcm(*inloop.sparse_rows(a_sample), g, np.ascontiguousarray(self.c, dtype=float), self.x,
                       *lti.args(), targets, runout, flutter, noise, force, pitch, quantum, open_loop,
                       *loop.remaining_outputs())
        loop.samples = loop.targets.size


class TrumActuator:
    """The TRUM model as the actuator: u is the effort, the drive is ``drive_map(u)``.

    Parameters
    ----------
    stepper : averaged or resolved stepper, at rest.
    drive_map : effort to drive command.
    timing : hold period and computation delay.
    force_constant_N_A, arm_length_m : make the force disturbance (A) a torque on the rotor
        (:func:`~trum_ros.servo.disturbances.force_torque_Nm`).
    """

    def __init__(self, stepper, drive_map: DriveMap, timing: SectorTiming, force_constant_N_A: float,
                 arm_length_m: float) -> None:
        self.stepper, self.drive_map, self.timing = stepper, drive_map, timing
        self.force_constant_N_A, self.arm_length_m = force_constant_N_A, arm_length_m
        self.base_load = LoadCommand.of_params(stepper.params)  # the config's load and imperfections stay
        self.reset()

    def reset(self) -> None:
        """Back to rest with the drive off; the head's position now is track 0."""
        self.stepper.reset()
        self.drive, self.torque_Nm = self.drive_map(0.0), 0.0
        self.stepper.set_drive(self.drive)
        self.stepper.set_load(self.base_load)
        self._read(self.stepper.advance(self.timing.hold_period_s))
        self.origin_rad = self.angle_rad

    def _read(self, traj) -> None:
        tip = traj.arm_tip_position_m[-1]
        self.angle_rad = head_angle_rad(float(traj.theta_z_rad[-1]), float(tip[0]), float(tip[1]))

    def position_m(self) -> float:
        """Head position (arc length from the start) now."""
        return (self.angle_rad - self.origin_rad) * self.arm_length_m

    def advance(self, u: np.ndarray, force_A: np.ndarray) -> None:
        """One sample: each effort over a hold period, the previous one still acting for the
        computation delay; the force disturbance as a torque over the same period."""
        hold, delay = self.timing.hold_period_s, self.timing.computation_delay_s
        torque = force_torque_Nm(force_A, self.force_constant_N_A, self.arm_length_m)
        for effort, torque_Nm in zip(np.asarray(u, dtype=float), torque):
            if torque_Nm != self.torque_Nm:  # a new load costs the stepper a full evaluation
                self.torque_Nm = float(torque_Nm)
                self.stepper.set_load(dataclasses.replace(
                    self.base_load, torque_z_Nm=self.base_load.torque_z_Nm + self.torque_Nm))
            if delay > 0.0:
                self.stepper.advance(delay)
            self.drive = self.drive_map(float(effort))
            self.stepper.set_drive(self.drive)
            self._read(self.stepper.advance(hold - delay))

    def run_compiled(self, loop: SensedLoop, lti: inloop.LtiMatrices, open_loop: bool = False) -> None:
        """Every remaining sample of ``loop`` in the compiled loop (:func:`~trum_ros.servo.inloop.run_trum`,
        the averaged model only) with the LTI controller ``lti``; with ``open_loop`` the
        loop's u is replayed instead.

        Raises
        ------
        DivergenceError
            The model diverged (the samples before it are in ``loop``).
        """
        st, timing, k = self.stepper, self.timing, loop.samples
        a = st.params.averaged
        hold, delay = timing.hold_period_s, timing.computation_delay_s
        settings = np.array([delay, hold - delay, a.time_step_s, a.quiet_time_step_s, a.tolerance,
                             st._limits[1], st._limits[2], a.output_rate_Hz, *st.system.output_constants,
                             self.origin_rad, self.arm_length_m, float(a.rotor_steps_per_period)])
        state = np.array([st.t_s, st._next_dt, float(st._quiet), float(st._fresh), self.angle_rad, self.torque_Nm,
                          float(st._resolve)])
        torque = np.ascontiguousarray(force_torque_Nm(loop.disturbances.force_A[k:loop.targets.size],
                                                      self.force_constant_N_A, self.arm_length_m))
        status, done = inloop.run_trum(
            st.state, st.system.packed, st.system.nodes.table, st.gauss_x, st.gauss_w, state, st._f0, st._aux0,
            st._stiff0, settings, *inloop.drive_tables(self.drive_map), self.base_load.torque_z_Nm, torque, *lti.args(),
            *loop.remaining_inputs(), open_loop, *loop.remaining_outputs())
        loop.samples = k + done
        st.t_s, st._next_dt, st._quiet, st._fresh = float(state[0]), float(state[1]), bool(state[2]), bool(state[3])
        st._resolve = bool(state[6])
        self.angle_rad, self.torque_Nm = float(state[4]), float(state[5])
        if done:
            self.drive = self.drive_map(float(loop.u[loop.samples - 1, -1]))
        if status == inloop.STEP_TOO_SMALL:
            raise DivergenceError(f"averaged integration stopped at t = {st.t_s:.9g} s: the step fell below its floor "
                                  f"of {STEP_FLOOR_S:g} s (the compiled loop does not say which state drove it: "
                                  f"run_sensed(..., compiled=False) names it)")
        if status == inloop.DIVERGED:
            raise DivergenceError(divergence_message("averaged", st.t_s, st.state, st.system.packed[P_H_COM],
                                                     st._limits))


@dataclass
class SensedRecord:
    """One row per sample: time, sector, target (tracks), sensed PES and true head error
    (tracks), and the output values u (n, outputs per sample)."""

    t_s: np.ndarray
    sector: np.ndarray
    target_track: np.ndarray
    pes_track: np.ndarray
    true_error_track: np.ndarray
    u: np.ndarray

    def log_arrays(self) -> dict[str, np.ndarray]:
        """The columns of the ``servo/pes`` log (:data:`~trum_ros.servo.log.PES_FIELDS`): the
        sensed PES, the head as target + true error, u (its first value per sample) as the effort."""
        return {"t_s": self.t_s, "pes_track": self.pes_track, "target_track": self.target_track,
                "head_track": self.target_track + self.true_error_track, "effort": self.u[:, 0],
                "hold": np.zeros(self.t_s.size, dtype=bool)}


def script_targets(lengths: Sequence[float], timing: SectorTiming, dwell_s: float, revolutions: int,
                   lead_s: float = SETTLE_S) -> tuple[np.ndarray, int]:
    """Target of every sample: ``lead_s`` on track 0, each seek followed for ``dwell_s``,
    then :data:`SETTLE_S` and ``revolutions`` whole revolutions on the last target; and
    the index of the first of those revolutions' samples."""
    steps = seek_script(lengths, timing, dwell_s, 0, lead_s)
    follow = int(round(SETTLE_S * timing.sample_rate_Hz)) + revolutions * timing.sectors_per_revolution
    targets = np.repeat([s.target_track for s in steps] + [steps[-1].target_track],
                        [s.samples for s in steps] + [follow])
    return targets, targets.size - revolutions * timing.sectors_per_revolution


class SensedLoop:
    """The loop's law, one sample at a time, whoever moves the actuator: read the head,
    make the sensed PES, tell the controller of a new target, record, return u.

    :func:`run_sensed` drives it with an actuator in this process; the servo node
    (:mod:`trum_ros.nodes.servo`) with the sim node's published arm tip, so both give the
    same PES for the same disturbances.

    Parameters
    ----------
    controller : a :class:`~trum_ros.servo.plugins.Controller` (reset here).
    timing : sectors, rates, track pitch.
    disturbances : at least ``targets.size`` samples of each source.
    targets : tracks, one per sample.
    pes_quantum_track : the sensed PES is rounded to this (0: not quantised).
    first_sample : the index of the loop's first sample in a longer run (its sector and
        time); not 0: the loop goes on from an earlier one with the same controller, which
        is not reset.
    previous_target : the earlier loop's last target (a change at the first sample is a seek).

    Raises
    ------
    ValueError
        The controller's sample period is not the timing's.
    """

    def __init__(self, controller: Controller, timing: SectorTiming, disturbances: Disturbances,
                 targets: np.ndarray, pes_quantum_track: float = 0.0, first_sample: int = 0,
                 previous_target: float | None = None) -> None:
        period = getattr(controller, "sample_period_s", timing.sample_period_s)
        if not math.isclose(period, timing.sample_period_s, rel_tol=1e-9):
            raise ValueError(f"the controller runs at {period:g} s, the servo at {timing.sample_period_s:g} s")
        self.controller, self.timing, self.disturbances = controller, timing, disturbances
        self.targets, self.pes_quantum_track = targets, pes_quantum_track
        n = targets.size
        self.first_sample, self.previous_target = first_sample, previous_target
        self.sector = (first_sample + np.arange(n)) % timing.sectors_per_revolution
        self.pes, self.true_error = np.empty(n), np.empty(n)
        self.u = np.empty((n, timing.outputs_per_sample))
        self.samples = 0
        self._seek = getattr(controller, "seek", None)
        if first_sample == 0:
            controller.reset()

    def sample(self, position_m: float) -> np.ndarray:
        """The next sample with the head at ``position_m``: u, one value per output.

        Raises
        ------
        ValueError
            The controller gave more output values than the timing holds.
        """
        k, d, pitch, targets = self.samples, self.disturbances, self.timing.track_pitch_m, self.targets
        before = targets[k - 1] if k else self.previous_target
        if before is not None and targets[k] != before and self._seek is not None:
            self._seek(float(targets[k] - before))
        error_m = position_m - targets[k] * pitch + d.runout_m[k] + d.flutter_m[k]
        sensed = (error_m + d.noise_m[k]) / pitch
        if self.pes_quantum_track > 0.0:
            sensed = self.pes_quantum_track * round(sensed / self.pes_quantum_track)
        u = np.asarray(self.controller.step(sensed, int(self.sector[k])), dtype=float)
        if u.size not in (1, self.u.shape[1]):
            raise ValueError(f"the controller gave {u.size} output values; the timing holds {self.u.shape[1]} "
                             "per sample")
        self.u[k] = u
        self.pes[k], self.true_error[k] = sensed, error_m / pitch
        self.samples = k + 1
        return self.u[k]

    def remaining_inputs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]:
        """From the next sample on, as the compiled loop (:mod:`trum_ros.servo.inloop`) takes
        them: targets, runout, flutter, noise, the track pitch and the PES quantum."""
        k, n, d = self.samples, self.targets.size, self.disturbances
        return (np.asarray(self.targets[k:], dtype=float), d.runout_m[k:n], d.flutter_m[k:n], d.noise_m[k:n],
                self.timing.track_pitch_m, self.pes_quantum_track)

    def remaining_outputs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The records from the next sample on, which the compiled loop fills: sensed PES,
        true error, u."""
        k = self.samples
        return self.pes[k:], self.true_error[k:], self.u[k:]

    @property
    def done(self) -> bool:
        """Every target has had its sample."""
        return self.samples == self.targets.size

    def record(self) -> SensedRecord:
        """The samples so far."""
        n = self.samples
        return SensedRecord((self.first_sample + np.arange(n)) * self.timing.sample_period_s, self.sector[:n],
                            self.targets[:n].astype(float), self.pes[:n].copy(), self.true_error[:n].copy(),
                            self.u[:n].copy())


def _compiles(actuator, loop: SensedLoop) -> bool:
    """Whether ``loop`` can run compiled on ``actuator``: an LTI controller (one with
    ``lti_matrices()`` and no ``seek``) and the VCM or the TRUM's averaged model."""
    if getattr(loop.controller, "lti_matrices", None) is None or loop._seek is not None:
        return False
    return isinstance(actuator, VcmActuator) or (isinstance(actuator, TrumActuator)
                                                 and getattr(actuator.stepper, "model", None) == "averaged")


def run_sensed(actuator, controller: Controller, timing: SectorTiming, disturbances: Disturbances,
               targets: np.ndarray, pes_quantum_track: float = 0.0, compiled: bool = True) -> SensedRecord:
    """Run the loop (:class:`SensedLoop`) over ``targets`` (tracks, one per sample) with
    ``actuator`` (:class:`VcmActuator` or :class:`TrumActuator`); the other parameters
    are :class:`SensedLoop`'s. An LTI controller on the VCM or the averaged TRUM runs in
    the compiled loop (:mod:`trum_ros.servo.inloop`) unless ``compiled`` is false; any
    other controller is called once per sample.

    Raises
    ------
    ValueError
        The controller's sample period is not the timing's, or it gives more output values
        than the timing holds.
    """
    actuator.reset()
    loop = SensedLoop(controller, timing, disturbances, targets, pes_quantum_track)
    if compiled and _compiles(actuator, loop):
        actuator.run_compiled(loop, controller.lti_matrices())
        return loop.record()
    for k in range(targets.size):
        actuator.advance(loop.sample(actuator.position_m()), disturbances.force_A[k])
    return loop.record()


@dataclass
class SensedMetrics:
    """Figures of a sensed run: the NSS figures of the sensed PES over the following
    revolutions, the true error's 3σ over the same samples, and every seek (settling of
    the true error)."""

    following: FollowingMetrics
    true_error_3sigma_track: float
    seeks: list[SeekMetrics]


def evaluate_sensed(record: SensedRecord, timing: SectorTiming, follow_start: int) -> SensedMetrics:
    """The figures of ``record``'s samples from ``follow_start`` on (whole revolutions) and
    of its seeks."""
    window = slice(follow_start, None)
    following = pes_metrics(record.pes_track[window], record.sector[window], timing.sectors_per_revolution)
    true_3sigma = 3.0 * float(np.std(record.true_error_track[window]))
    seeks = seek_metrics(record.t_s, record.true_error_track, record.target_track)
    return SensedMetrics(following, true_3sigma, seeks)


def summary(metrics: SensedMetrics, timing: SectorTiming) -> dict:
    """The run's figures as one flat mapping: % of track and nm (for ``--json``)."""
    f, pitch_nm = metrics.following, timing.track_pitch_m * 1e9
    out = {"track_pitch_m": timing.track_pitch_m, "sample_rate_Hz": timing.sample_rate_Hz,
           "sectors_per_revolution": timing.sectors_per_revolution, "revolutions": f.revolutions}
    for name, track in (("nrpe_3sigma", f.nrro_3sigma_track), ("rpe_pp", f.rpe_pp_track),
                        ("rpe_3sigma", f.rro_3sigma_track), ("pes_3sigma", f.pes_3sigma_track),
                        ("true_error_3sigma", metrics.true_error_3sigma_track)):
        out[f"{name}_percent"] = 100.0 * track
        out[f"{name}_nm"] = pitch_nm * track
    # strict JSON: an exactly repeating PES's infinite F is null
    out.update(rro_f_statistic=f.rro_f_statistic if math.isfinite(f.rro_f_statistic) else None,
               rro_p_value=f.rro_p_value, rro_significant=f.rro_significant,
               seeks=[{"distance_track": s.distance_track,
                       "settle_write_s": None if math.isnan(s.settle_write_s) else s.settle_write_s,
                       "settle_read_s": None if math.isnan(s.settle_read_s) else s.settle_read_s,
                       "overshoot_track": s.overshoot_track} for s in metrics.seeks])
    return out


def format_summary(out: dict) -> str:
    """:func:`summary` as text (what ``trum servo --plant`` prints)."""
    def ms(value: float | None) -> str:
        return "not settled" if value is None else f"{value * 1e3:.3f} ms"

    lines = [f"{'seek':>8}  {'settle ±10 % (write)':>20}  {'settle ±15 % (read)':>20}  {'overshoot':>12}"
             ] if out["seeks"] else []
    lines += [f"{s['distance_track']:>+8g}  {ms(s['settle_write_s']):>20}  {ms(s['settle_read_s']):>20}  "
              f"{s['overshoot_track']:>9.3f} tr" for s in out["seeks"]]
    lines.append(f"track following over {out['revolutions']} revolutions ({out['sectors_per_revolution']} sectors, "
                 f"{out['sample_rate_Hz'] / 1e3:g} kHz, {out['track_pitch_m'] * 1e9:g} nm tracks), in % of track (nm):")
    for key, name in (("nrpe_3sigma", "NRPE 3σ"), ("rpe_pp", "RPEpp"), ("rpe_3sigma", "RPE 3σ"),
                      ("pes_3sigma", "PES 3σ (sensed)"), ("true_error_3sigma", "true error 3σ")):
        lines.append(f"  {name:<18} {out[key + '_percent']:8.3f} %  ({out[key + '_nm']:.2f} nm)")
    f_text = "∞" if out["rro_f_statistic"] is None else f"{out['rro_f_statistic']:.3g}"
    lines.append(f"  repeatable part: significant (F = {f_text})" if out["rro_significant"] else
                 f"  repeatable part: not above the NRPE's average (F = {f_text}, p = {out['rro_p_value']:.2g}): "
                 "no repeatable content")
    return "\n".join(lines)
