"""The servo report's benchmark section: the TRUM (both springs, with and without the
thesis's imperfections) beside the NSS benchmark's VCM, each in the sensed loop under the
same NSS disturbances (:func:`~trum_ros.servo.benchmark_run.run_benchmark`, one seed),
seeks and track following.

Writes ``sensed_seeks.png`` (the true head error after each seek), ``sensed_settle.png``
(settling against seek length, with the VCM datasheet figures) and ``sensed_pes.png`` (the
sensed PES in track following and its spectrum); :func:`sensed_markdown` is the section's
text.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy import signal

from trum_ros.model.params import load_params
from trum_ros.resources import config_path
from trum_ros.servo.benchmark_run import DEFAULT_CONTROLLER, BenchmarkSetup, run_benchmark

#: VCM drives' datasheet seek times (a 2.5"/3.5" drive's): single track and average
DATASHEET_SINGLE_TRACK_S = 1e-3
DATASHEET_AVERAGE_S = (8e-3, 13e-3)
#: (label, plant, config, imperfections, with the seeks) of the runs: the TRUM's four cases,
#: the VCM with the seeks and, as the benchmark runs it, track following alone (its
#: track-following PID rings for tens of ms after a long seek)
SENSED_CASES = (
    ("TRUM, pull spring", "trum", "hdd_pull_spring.yaml", "none", True),
    ("TRUM, pull spring, case 3", "trum", "thesis_case3.yaml", "tilt 1e-5 rad + bias 2e-4 N·m about y", True),
    ("TRUM, cylinder spring", "trum", "hdd_cylinder_spring.yaml", "none", True),
    ("TRUM, cylinder spring, case 4", "trum", "thesis_case4.yaml", "tilt 1e-5 rad + bias 2e-4 N·m about y", True),
    ("VCM (NSS benchmark, nominal)", "vcm-nss", None, "—", True),
    ("VCM, track following only", "vcm-nss", None, "—", False),
)


def run_sensed_case(job: tuple[str, str | None, tuple[float, ...], float, int, int, tuple[str, ...]]) -> tuple:
    """One sensed run (in a worker process): (summary, record arrays, first evaluated
    sample, wall s)."""
    plant, config, seeks, dwell_s, revolutions, seed, overrides = job
    started = time.perf_counter()
    motor = load_params(config_path(config), list(overrides)) if config else None
    run = run_benchmark(BenchmarkSetup(plant=plant, motor=motor, seeks=seeks, dwell_s=dwell_s,
                                       revolutions=revolutions, seed=seed))
    r = run.record
    follow_start = r.t_s.size - revolutions * run.summary["sectors_per_revolution"]
    arrays = {"t_s": r.t_s, "pes_track": r.pes_track, "target_track": r.target_track,
              "true_error_track": r.true_error_track}
    return run.summary, arrays, follow_start, time.perf_counter() - started


def sensed_jobs(seeks: Sequence[float], dwell_s: float, revolutions: int, seed: int,
                overrides: Sequence[str]) -> list[tuple]:
    """The jobs of :data:`SENSED_CASES` for :func:`run_sensed_case`."""
    return [(plant, config, tuple(seeks) if with_seeks else (), dwell_s, revolutions, seed, tuple(overrides))
            for _, plant, config, _, with_seeks in SENSED_CASES]


def plot_sensed(out: Path, results: list, seeks: Sequence[float]) -> list[Path]:
    """The section's three figures from the results of :func:`run_sensed_case`."""
    paths = [out / "sensed_seeks.png", out / "sensed_settle.png", out / "sensed_pes.png"]
    fig = Figure(figsize=(11, 7), dpi=110)
    axes = fig.subplots(2, max(1, (len(seeks) + 1) // 2), squeeze=False).ravel()
    for (label, *_), (summary, a, _, _) in zip(SENSED_CASES, results):
        starts = np.flatnonzero(np.diff(a["target_track"]) != 0) + 1
        for ax, k0 in zip(axes, starts):
            near = (a["t_s"] >= a["t_s"][k0] - 0.2e-3) & (a["t_s"] < a["t_s"][k0] + 5e-3)
            ax.plot((a["t_s"][near] - a["t_s"][k0]) * 1e3, a["true_error_track"][near], label=label, lw=0.8)
    for ax, seek in zip(axes, seeks):
        ax.axhspan(-0.1, 0.1, color="0.85", zorder=0)
        ax.axvline(DATASHEET_SINGLE_TRACK_S * 1e3, color="k", ls=":", lw=0.8)
        ax.set_title(f"{seek:+g}-track seek")
        ax.set_xlabel("time from the seek command (ms)")
        ax.set_ylabel("head − target (track)")
        ax.set_ylim(-1.2 * abs(seek) - 0.3, 0.6 + 0.1 * abs(seek))
    axes[0].legend(fontsize=7)
    fig.suptitle("Seek profiles under the NSS disturbances (true head error; grey ±0.1 track, "
                 "dotted: a VCM drive's 1 ms single-track seek)")
    fig.tight_layout()
    fig.savefig(paths[0])

    fig = Figure(figsize=(8, 5), dpi=110)
    ax = fig.subplots()
    for (label, *_), (summary, _, _, _) in zip(SENSED_CASES, results):
        if not summary["seeks"]:
            continue
        settle = [s["settle_write_s"] for s in summary["seeks"]]
        ax.plot([abs(s["distance_track"]) for s in summary["seeks"]],
                [np.nan if v is None else v * 1e3 for v in settle], "o-", label=label)
    ax.axhspan(*(v * 1e3 for v in DATASHEET_AVERAGE_S), color="tab:orange", alpha=0.15,
               label="VCM datasheet: average seek 8–13 ms")
    ax.axhline(DATASHEET_SINGLE_TRACK_S * 1e3, color="k", ls=":", label="VCM datasheet: single track ≈ 1 ms")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("seek length (tracks of 254 nm)")
    ax.set_ylabel("settle to ±10 % (write), ms")
    ax.set_title("Seek settling under the NSS disturbances")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(paths[1])

    fig = Figure(figsize=(11, 7), dpi=110)
    follow, spectrum = fig.subplots(2, 1)
    for (label, plant, *_), (summary, a, k0, _) in zip(SENSED_CASES, results):
        if plant == "vcm-nss" and summary["seeks"]:
            continue  # the PID's ringing after the long seek: its track following is the next run's
        pes = a["pes_track"][k0:]
        revolutions = np.arange(pes.size) / summary["sectors_per_revolution"]
        follow.plot(revolutions, pes, lw=0.5, label=label)
        f, psd = signal.welch(pes, fs=summary["sample_rate_Hz"], nperseg=min(pes.size, 1024))
        spectrum.loglog(f[1:], np.sqrt(psd[1:]), lw=0.8, label=label)
    follow.set_xlabel("spindle revolutions")
    follow.set_ylabel("sensed PES (track)")
    follow.set_title("Track following under the NSS disturbances (sensed PES, noise included)")
    follow.legend(fontsize=7)
    spectrum.set_xlabel("frequency (Hz)")
    spectrum.set_ylabel("PES amplitude density (track/√Hz)")
    spectrum.set_title("PES spectrum (Welch)")
    fig.tight_layout()
    fig.savefig(paths[2])
    return paths


def _ms(value: float | None) -> str:
    return "—" if value is None or math.isnan(value) else f"{value * 1e3:.2f}"


def sensed_markdown(results: list, seeks: Sequence[float], dwell_s: float, revolutions: int, seed: int) -> str:
    """The section's text: one row per case, the datasheet line, what was run."""
    head = ("| plant | imperfections | controller | " + " | ".join(f"{s:g}-track settle write (ms)" for s in seeks)
            + " | NRPE 3σ (%) | RPEpp (%) | PES 3σ (%) | true error 3σ (%) | PES 3σ (nm) |")
    rows = [head, "|" + "---|" * (len(seeks) + 8)]
    for (label, plant, _, imperfections, _), (s, _, _, _) in zip(SENSED_CASES, results):
        cells = [_ms(seek["settle_write_s"]) for seek in s["seeks"]] or ["no seek"] * len(seeks)
        rows.append(f"| {label} | {imperfections} | {DEFAULT_CONTROLLER[plant]} | " + " | ".join(cells)
                    + f" | {s['nrpe_3sigma_percent']:.2f} | {s['rpe_pp_percent']:.2f} | {s['pes_3sigma_percent']:.2f}"
                      f" | {s['true_error_3sigma_percent']:.2f} | {s['pes_3sigma_nm']:.1f} |")
    rows.append(f"| VCM datasheet (typical drive) | | | {DATASHEET_SINGLE_TRACK_S * 1e3:g} (single track) | "
                + " | ".join([""] * (len(seeks) - 1))
                + f" | | | | | average seek {DATASHEET_AVERAGE_S[0] * 1e3:g}–{DATASHEET_AVERAGE_S[1] * 1e3:g} ms |")
    wall = sum(r[3] for r in results)
    return f"""## Under the NSS benchmark's disturbances (sensed PES)

The same seeks on the TRUM's four cases and on the NSS benchmark's nominal VCM, each in the
sensed loop (`trum servo --plant`, [servo.md](servo.md#the-nss-benchmark-sensed-pes-disturbances-vcm)):
the controller sees only the sensed PES, at 220 sectors × 7200 rpm (26.4 kHz), 254 nm
tracks, with the output held over half a sample and the benchmark's 10 µs computation
delay, under its runout, flutter, sensor noise and force disturbance (seed {seed}; the TRUM
takes the force as the torque the VCM's force constant and the arm make of it). Seeks of
{', '.join(f'{s:g}' for s in seeks)} tracks of 254 nm, each followed for {dwell_s * 1e3:g} ms (twice that for
1000 tracks), then 10 ms and {revolutions} revolutions of track following, evaluated by the
benchmark's metric (NRPE 3σ, RPEpp, PES 3σ on the raw sensed samples; the true error is
the head's, without the sensor noise). Settle: of the true error, into ±10 % of a track
and staying there until the next seek (— : not within the dwell). The TRUM runs the PTOS
(`ptos`, amplitude drive, speed estimated from the PES), the VCM the benchmark's example
PID with notches (`nss-pid`, a track-following design: linear, no current limit, no seek
mode, so its long seeks ring; a drive seeks with a separate mode): its figures after the
seeks carry the 1000-track seek's ringing, its track following is the next row's, a run
without seeks as the benchmark's. Under these disturbances the true error's 3σ is 7–9 % of
a track, so the ±10 % write window is only just held: a settling time is when the last
excursion out of it ended. {wall:.0f} s of worker wall time.

{chr(10).join(rows)}

![seek profiles under the disturbances](sensed_seeks.png)

![settling against the datasheet](sensed_settle.png)

![sensed PES and its spectrum](sensed_pes.png)
"""
