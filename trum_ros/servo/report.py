"""The servo report: seeks and track following for both springs, with and without the
thesis's imperfections, in each drive mode, beside the VCM figures (``trum servo --report DIR``);
then the same seeks in the sensed loop under the NSS benchmark's disturbances, the TRUM beside
the benchmark's VCM (:mod:`trum_ros.servo.sensed_report`).

Writes ``DIR/servo_report.md`` (tables and assumptions), ``DIR/servo_seeks.png`` (seek
profiles) and ``DIR/servo_pes.png`` (PES over the whole run and in track following), the
plots of the report's own drive mode, and the sensed section's ``sensed_*.png``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from trum_ros.model.params import load_params
from trum_ros.resources import config_path
from trum_ros.servo.controller import DRIVE_MODES, ServoParams
from trum_ros.servo.loop import ScriptStep, evaluate, run_in_process, seek_script
from trum_ros.servo.metrics import metrics_dict
from trum_ros.servo.sensed_report import plot_sensed, run_sensed_case, sensed_jobs, sensed_markdown
from trum_ros.servo.speed_map import speed_map_at

#: (label, config, imperfections) of the four runs
CASES = (
    ("pull spring", "hdd_pull_spring.yaml", "none"),
    ("pull spring, case 3", "thesis_case3.yaml", "tilt 1e-5 rad + bias 2e-4 N·m about y"),
    ("cylinder spring", "hdd_cylinder_spring.yaml", "none"),
    ("cylinder spring, case 4", "thesis_case4.yaml", "tilt 1e-5 rad + bias 2e-4 N·m about y"),
)
#: every run starts from rest
OVERRIDES = ("solver.initial_spin_rad_s=0",)
#: an average seek: a third of a 2.5" drive's stroke (heads over r = 15–31 mm with a 20 mm
#: arm: ≈ 0.8 rad; a third is 0.27 rad)
AVERAGE_SEEK_RAD = 0.27


def _run(job: tuple[str, ServoParams, list[ScriptStep], int]) -> tuple[dict, dict, float]:
    """One in-process run (in a worker process): (metrics, arrays, wall s)."""
    from trum_ros.model.averaged import AveragedStepper

    config, sp, steps, revolutions = job
    started = time.perf_counter()
    record = run_in_process(AveragedStepper(load_params(config_path(config), list(OVERRIDES))), sp, steps)
    return metrics_dict(*evaluate(record, sp, revolutions)), record.arrays(), time.perf_counter() - started


def _ms(value: float) -> str:
    return "—" if math.isnan(value) else f"{value * 1e3:.2f}"


def write_report(directory: str | Path, params: ServoParams, seeks: Sequence[float], dwell_s: float,
                 revolutions: int, workers: int = 2, average_dwell_s: float = 40e-3, seed: int = 1) -> Path:
    """Run the four cases plus an average seek, and the sensed cases, and write the report;
    returns the .md path.

    Parameters
    ----------
    directory : output folder (created).
    params : servo parameters.
    seeks : seek lengths (tracks).
    dwell_s : time on each target.
    revolutions : track-following revolutions at the end (≥ 2).
    workers : parallel processes (1: all in this process).
    average_dwell_s : time given to the average seek (it takes ≈ 27 ms).
    seed : of the sensed section's disturbances.
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    script = seek_script(seeks, params, dwell_s, revolutions)
    average_tracks = round(AVERAGE_SEEK_RAD * params.track_per_rad)
    modes = (params.drive_mode,) + tuple(m for m in DRIVE_MODES if m != params.drive_mode)
    jobs = []
    for mode in modes:
        sp = dataclasses.replace(params, drive_mode=mode)
        jobs += [(config, sp, script, revolutions) for _, config, _ in CASES]
        jobs.append((CASES[0][1], sp, seek_script([average_tracks], sp, average_dwell_s), 0))
    sensed = sensed_jobs(seeks, dwell_s, revolutions, seed, OVERRIDES)
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            sensed_pending = pool.map(run_sensed_case, sensed)  # queued first: the longest runs
            results = list(pool.map(_run, jobs))
            sensed_results = list(sensed_pending)
    else:
        results = [_run(job) for job in jobs]
        sensed_results = [run_sensed_case(job) for job in sensed]
    per_mode = len(CASES) + 1
    by_mode = {mode: results[k * per_mode:(k + 1) * per_mode] for k, mode in enumerate(modes)}
    _plot_seeks(out / "servo_seeks.png", by_mode[params.drive_mode][:len(CASES)], seeks, params.drive_mode)
    _plot_pes(out / "servo_pes.png", by_mode[params.drive_mode][:len(CASES)], params, revolutions)
    path = out / "servo_report.md"
    drive_Hz = load_params(config_path(CASES[0][1])).drive.frequency_Hz
    plot_sensed(out, sensed_results, seeks)
    path.write_text(_markdown(by_mode, params, seeks, dwell_s, revolutions, average_tracks, drive_Hz)
                    + "\n" + sensed_markdown(sensed_results, seeks, dwell_s, revolutions, seed))
    return path


def _plot_seeks(path: Path, results: list, seeks: Sequence[float], mode: str) -> None:
    fig = Figure(figsize=(11, 7), dpi=110)
    axes = fig.subplots(2, (len(seeks) + 1) // 2, squeeze=False).ravel()
    for (label, _, _), (metrics, a, _) in zip(CASES, results):
        segment = np.cumsum(np.diff(a["target_track"], prepend=a["target_track"][0]) != 0)
        for k, (ax, seek) in enumerate(zip(axes, metrics["seeks"])):
            near = (a["t_s"] >= seek["start_s"] - 0.2e-3) & (a["t_s"] < seek["start_s"] + 5e-3)
            keep = near & ((segment == k + 1) | (a["t_s"] < seek["start_s"]))
            ax.plot((a["t_s"][keep] - seek["start_s"]) * 1e3, a["pes_track"][keep], label=label)
    for ax, seek in zip(axes, results[0][0]["seeks"]):
        ax.axhspan(-0.1, 0.1, color="0.85", zorder=0)
        ax.set_title(f"{seek['distance_track']:+g}-track seek")
        ax.set_xlabel("time from the seek command (ms)")
        ax.set_ylabel("PES (track)")
        ax.set_ylim(-1.2 * abs(seek["distance_track"]) - 0.2, 0.6 + 0.05 * abs(seek["distance_track"]))
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Seek profiles, {mode} drive (grey: ±0.1 track, the write window)")
    fig.tight_layout()
    fig.savefig(path)


def _plot_pes(path: Path, results: list, params: ServoParams, revolutions: int) -> None:
    fig = Figure(figsize=(11, 7), dpi=110)
    whole, follow = fig.subplots(2, 1)
    samples = int(math.ceil(revolutions * params.samples_per_revolution)) + 1
    for (label, _, _), (_, a, _) in zip(CASES, results):
        whole.semilogy(a["t_s"] * 1e3, np.abs(a["pes_track"]) + 1e-5, label=label, lw=0.8)
        t = a["t_s"][-samples:]
        follow.plot((t - t[0]) * params.spindle_rpm / 60.0, a["pes_track"][-samples:], label=label, lw=0.8)
    whole.axhline(0.1, color="k", lw=0.6, ls="--")
    whole.set_xlabel("time (ms)")
    whole.set_ylabel("|PES| (track)")
    whole.set_title("PES of the whole run (seeks, then track following)")
    follow.set_xlabel("spindle revolutions")
    follow.set_ylabel("PES (track)")
    follow.set_title(f"Track following, {params.drive_mode} drive ({revolutions} revolutions at "
                     f"{params.spindle_rpm:g} rpm)")
    whole.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def _markdown(by_mode: dict, p: ServoParams, seeks: Sequence[float], dwell_s: float, revolutions: int,
              average_tracks: int, drive_Hz: float) -> str:
    """The report's text; ``drive_Hz``: the drive frequency of the default motor."""
    nm = p.track_pitch_m * 1e9
    span = speed_map_at("frequency", drive_Hz).frequency_Hz
    frequencies = f"{min(span) / 1e3:g}–{max(span) / 1e3:g} kHz"
    head = "| drive | case | imperfections | " + " | ".join(f"{s:g}-track settle write / read (ms)" for s in seeks)
    head += " | max overshoot (track) | PES 3σ (track) | RRO 3σ | NRRO 3σ | PES 3σ (nm) |"
    rows = [head, "|" + "---|" * (len(seeks) + 8)]
    for mode, results in by_mode.items():
        for (label, _, imperfections), (metrics, _, _) in zip(CASES, results):
            f = metrics["following"]
            cells = [f"{_ms(s['settle_write_s'])} / {_ms(s['settle_read_s'])}" for s in metrics["seeks"]]
            over = max(s["overshoot_track"] for s in metrics["seeks"])
            rows.append(f"| {mode} | {label} | {imperfections} | " + " | ".join(cells)
                        + f" | {over:.3f} | {f['pes_3sigma_track']:.4f} | {f['rro_3sigma_track']:.4f} | "
                          f"{f['nrro_3sigma_track']:.4f} | {f['pes_3sigma_track'] * nm:.2f} |")
    average = {mode: results[-1][0]["seeks"][0] for mode, results in by_mode.items()}
    average_rows = "\n".join(f"| {mode} | {_ms(a['settle_write_s'])} | {_ms(a['settle_read_s'])} | "
                             f"{a['overshoot_track']:.3f} |" for mode, a in average.items())
    main = by_mode[p.drive_mode]
    peak_speed = float(np.max(np.abs(main[-1][1]["omega_z_rad_s"])))
    wall = sum(r[2] for results in by_mode.values() for r in results)
    omega_n = math.sqrt(p.position_gain_1_s * p.speed_gain_1_s)
    zeta = math.sqrt(p.speed_gain_1_s / (4.0 * p.position_gain_1_s))
    fields = "\n".join(f"| `{f.name}` | {getattr(p, f.name)} |" for f in dataclasses.fields(p))
    return f"""# Closed-loop HDD servo on the virtual TRUM

Generated by `trum servo --report DIR` (in-process, averaged model; {wall:.0f} s of worker
wall time). Each run: track 0, then seeks of {', '.join(f'{s:g}' for s in seeks)} tracks,
each followed for {dwell_s * 1e3:g} ms (twice that for 1000 tracks), then {revolutions}
spindle revolutions of track following on the last track; in each of the three ways a
TRUM is driven.
Settle: from the seek command until the PES is within ±10 % (write) or ±15 % (read) of a
track and stays there until the next seek (— : not within the dwell). Overshoot: past the
target in the seek's direction. PES 3σ over the whole revolutions, split as in the IEEJ/NSS
HDD servo benchmark into the repeatable part (RRO 3σ: of the PES averaged over the
revolutions at each spindle angle) and the non-repeatable rest (NRRO 3σ: 3·√ of the mean
per-angle variance), on the raw samples, each at its nearest angle.

{chr(10).join(rows)}

**Two plants.** In the amplitude and frequency modes (a travelling wave, φ = ±90°) the
teeth grip the rotor: it runs within ≈ 0.3 ms to the no-load speed the wave sets, so the
TRUM is a speed source, and the servo commands a speed through the measured speed map
(`trum_ros.servo.speed_map`). At the target the voltage goes to zero and friction holds
the rotor still, which rejects the tilt, the bias torque and the spring's modes: these
modes settle every seek in all four cases. In the phase mode at full voltage the standing
part of the wave (cos φ) lifts the rotor and the travelling part (sin φ) pushes it: the
rotor floats, a double integrator behind the envelope's lag, and the imperfections' forces
move it (the radial mode of the pull spring leaves a few hundredths of a track, the softer
cylinder spring's ≈ 330 Hz mode, damping ratio 0.02, is rung by the seeks' accelerations
near the loop's bandwidth). The frequency mode sets the speed with the frequency over its
fastest fifth ({frequencies} at {p.max_voltage_V:g} V) and with the voltage at {max(span) / 1e3:g} kHz below:
above the resonance the speed is not a unique function of the frequency (see the speed
map's docstring), and the frequency alone gives no speed below ≈ 26 rad/s.

Average seek (a third of the stroke: {average_tracks} tracks = {AVERAGE_SEEK_RAD} rad,
pull spring):

| drive | settle write (ms) | settle read (ms) | overshoot (track) |
|---|---|---|---|
{average_rows}

The plots are of the {p.drive_mode} mode:

![seek profiles](servo_seeks.png)

![PES](servo_pes.png)

## Beside the VCM

| | TRUM here ({p.drive_mode} drive) | VCM |
|---|---|---|
| speed, torque | no-load ≈ 130 rad/s (1240 rpm), stall ≈ 1.8 mN·m | thesis reference: 900 rpm at 4 N·mm |
| single-track seek | {_ms(main[0][0]['seeks'][0]['settle_write_s'])} ms (pull spring, write) | about 1 ms (typical drive) |
| average seek | {_ms(average[p.drive_mode]['settle_write_s'])} ms (write) | 8–13 ms (typical drive) |

The TRUM gives less torque than the VCM (1.8 against 4 mN·m at the thesis's figures); its
speed is not the limit in any of these seeks (the average seek peaks at
{peak_speed:.0f} rad/s of its 130). A long seek follows the PTOS profile at
{p.profile_acceleration_track_s2 / p.track_per_rad:.0f} rad/s², half of the ≈ 3000 rad/s² the motor gives
at full effort: at full effort the average seek would still take ≈ 2·√(θ/a) ≈ 19 ms, twice
the VCM's. Short seeks are the TRUM's strength: the single-track seek settles in under the
VCM's millisecond. What limits the servo is the wave envelope: the stator answers a drive
change with its mechanical time constant 2Q/ω ≈ 0.3 ms. As a speed source the loop closes
at k1 = {p.source_position_gain_1_s:g} 1/s (≈ {p.source_position_gain_1_s / (2 * math.pi):.0f} Hz)
with {p.source_speed_feedback:g}× speed feedback; as a double integrator (phase mode) a phase
lead cancels part of the lag and the loop closes at ωn = {omega_n:.0f} rad/s
(≈ {omega_n / (2 * math.pi):.0f} Hz, ζ = {zeta:.2f}). A VCM loop crosses over at 1–2 kHz.

## Assumptions

* Track pitch {nm:g} nm (≈ {25.4e-3 / p.track_pitch_m / 1e3:.0f} ktpi): a 2015-era 2.5" drive
  (500 GB–1 TB per platter, 300–400 ktpi). Changing it scales every track figure.
* Head = arm tip at {p.arm_length_m * 1e3:g} mm: its angle about the motor axis (from
  `arm_tip/position`, so it carries the rotor's lateral motion and the arm's vibration)
  times the arm length. No head-disk runout, no PES sensor noise: the RRO and NRRO here
  are the motor's own (the rotor's rippling and the residual wave push); a disk adds its
  own runout on top (`trum servo --plant trum`: the sensed loop under the NSS benchmark's
  disturbances, [servo.md](servo.md#the-nss-benchmark-sensed-pes-disturbances-vcm)).
* Servo rate {p.sample_rate_Hz / 1e3:g} kHz ({p.samples_per_revolution:.0f} servo sectors
  at {p.spindle_rpm:g} rpm), zero computation delay, the state read at each sample.
* Drives: amplitude mode, both phases at the speed map's voltage (up to {p.max_voltage_V:g} V)
  at {drive_Hz / 1e3:g} kHz; frequency mode, the speed map's frequency ({frequencies}) and voltage; phase
  mode, sin φ = the effort at {p.max_voltage_V:g} V and {drive_Hz / 1e3:g} kHz. The
  direction is the sign of φ. The speed maps are measured on the default motor and used
  unchanged on the other configs (the speed feedback covers the difference). The friction
  hold (`hold_band_track`) is off, see the controller's docstring for why.
* Model: the averaged integrator at its default numerics, `solver.initial_spin_rad_s=0`;
  the motor's parameters are the configs' own (`config/*.yaml`).

## Servo parameters ({p.drive_mode} mode; the others differ only in `drive_mode`)

| parameter | value |
|---|---|
{fields}
"""
