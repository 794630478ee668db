"""PNG figures of runs and studies (matplotlib, no display needed).

Figures of one run follow the thesis: time signal and spectrum per DOF (Figs 6.3–6.50),
X–Y trajectories of the rotor's lateral displacement and tilt rate (Figs 6.51–6.58), and
rotor speed, stator modal amplitude and axial height over time (Figs 7.1–7.4). Figures of
studies: speed–, efficiency– and power–torque curves (Figs 7.8–7.14), case bar charts
(Tables 6.6–6.7), Monte Carlo histograms with the parameter ranking, and the uncertainty
study's bands beside the thesis and its tornado charts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from trum_ros.analysis.peaks import CHANNELS, Channel
from trum_ros.analysis.spectrum import RIPPLE_BAND_HZ, amplitude_spectrum
from trum_ros.io.published_log import trajectory_column
from trum_ros.model.trajectory import Trajectory

#: Most points drawn per time-signal line (longer records are strided).
MAX_PLOT_POINTS = 20_000
#: Most drive periods over which the modal coordinates themselves are drawn.
MAX_DRAWN_PERIODS = 200
DPI = 110


def _stride(n: int) -> int:
    return max(1, n // MAX_PLOT_POINTS)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path


def plot_signal(channel: Channel, start_s: float, values: np.ndarray, sample_rate_Hz: float,
                drive_frequency_Hz: float | None, path: Path) -> Path:
    """Time signal (top) and amplitude spectrum (bottom) of one channel's column ``values``
    (SI units), sampled uniformly at ``sample_rate_Hz`` from ``start_s``."""
    x = channel.scale * channel.prepare(values)
    t = start_s + np.arange(x.size) / sample_rate_Hz
    s = _stride(x.size)
    fig = Figure(figsize=(8, 6))
    top, bottom = fig.subplots(2, 1)
    top.plot(t[::s] * 1e3, x[::s], lw=0.6)
    top.set(xlabel="time (ms)", ylabel=f"{channel.name} ({channel.unit})", title=f"{channel.group}: {channel.name}")
    freq, spec = amplitude_spectrum(x, sample_rate_Hz)
    bottom.loglog(freq[1:], np.maximum(spec[1:], 1e-30), lw=0.6)
    bottom.axvspan(*RIPPLE_BAND_HZ, color="tab:orange", alpha=0.15, label="rippling band")
    if drive_frequency_Hz is not None:
        bottom.axvline(drive_frequency_Hz, color="tab:red", ls="--", lw=0.8,
                       label=f"drive {drive_frequency_Hz / 1e3:.1f} kHz")
    positive = spec[1:][spec[1:] > 0]
    if positive.size:
        bottom.set_ylim(max(positive.max() * 1e-9, positive.min()), positive.max() * 3)
    bottom.set(xlabel="frequency (Hz)", ylabel=f"amplitude ({channel.unit})")
    bottom.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def plot_channel(traj: Trajectory, channel: Channel, drive_frequency_Hz: float, path: Path) -> Path:
    """:func:`plot_signal` of one channel of a trajectory."""
    return plot_signal(channel, float(traj.t_s[0]), trajectory_column(traj, channel.column), traj.sample_rate_Hz,
                       drive_frequency_Hz, path)


def plot_xy(traj: Trajectory, path: Path) -> Path:
    """Rotor lateral displacement x–y (nm) and tilt-rate vector ωx–ωy (rad/s)."""
    s = _stride(len(traj))
    fig = Figure(figsize=(10, 4.8))
    left, right = fig.subplots(1, 2)
    left.plot(traj.position_m[::s, 0] * 1e9, traj.position_m[::s, 1] * 1e9, lw=0.5)
    left.set(xlabel="x (nm)", ylabel="y (nm)", title="rotor displacement, X–Y plane")
    right.plot(traj.angular_velocity_rad_s[::s, 0], traj.angular_velocity_rad_s[::s, 1], lw=0.5, color="tab:green")
    right.set(xlabel="ωx (rad/s)", ylabel="ωy (rad/s)", title="rotor tilt-rate vector, X–Y plane")
    for ax in (left, right):
        ax.set_aspect("equal", adjustable="datalim")
    return _save(fig, path)


def plot_speed_and_stator(traj: Trajectory, path: Path) -> Path:
    """Rotor speed, stator modal coordinates with their amplitude, and rotor height over time."""
    s = _stride(len(traj))
    t = traj.t_s[::s] * 1e3
    fig = Figure(figsize=(8, 8))
    speed, modal, height = fig.subplots(3, 1, sharex=True)
    speed.plot(t, traj.angular_velocity_rad_s[::s, 2], lw=0.8)
    speed.set(ylabel="ωz (rad/s)", title="rotor speed, stator amplitude and rotor height")
    # The modal coordinates oscillate at the drive frequency: draw them only where the
    # record holds few enough periods to see them (start-up, Fig 7.1), the envelope always.
    amplitude = np.hypot(traj.modal_m[:, 0], traj.modal_m[:, 1]) * 1e6
    periods = (traj.t_s[-1] - traj.t_s[0]) * float(np.median(traj.drive_frequency_Hz))
    if s == 1 and periods <= MAX_DRAWN_PERIODS:
        modal.plot(t, traj.modal_m[:, 0] * 1e6, lw=0.3, label="ξ_A")
        modal.plot(t, traj.modal_m[:, 1] * 1e6, lw=0.3, label="ξ_B")
    modal.plot(t, amplitude[::s], lw=1.0, color="k", label="|ξ|")
    modal.set(ylabel="stator modal amplitude (µm)")
    modal.legend(loc="lower right", fontsize=8)
    height.plot(t, (traj.position_m[::s, 2] - traj.position_m[-1, 2]) * 1e9, lw=0.8, color="tab:purple")
    height.set(xlabel="time (ms)", ylabel="rotor z − final z (nm)")
    return _save(fig, path)


def write_run_plots(traj: Trajectory, drive_frequency_Hz: float, out_dir: Path) -> list[Path]:
    """All figures of one run into ``out_dir``; returns their paths."""
    paths = [plot_channel(traj, c, drive_frequency_Hz, out_dir / f"{c.name}.png") for c in CHANNELS]
    paths.append(plot_xy(traj, out_dir / "xy_trajectory.png"))
    paths.append(plot_speed_and_stator(traj, out_dir / "speed_and_stator.png"))
    return paths


def plot_speed_torque(curves: Mapping[str, Sequence[Mapping[str, float]]], label: str, path: Path) -> Path:
    """Speed–, efficiency– and output-power–torque curves, one line per parameter value.

    Parameters
    ----------
    curves : parameter value (as text) -> points with ``torque_Nm``, ``omega_rad_s``,
        ``efficiency``, ``output_power_W``; torque and speed are drawn as magnitudes.
    label : the swept parameter (legend title).
    path : PNG to write.
    """
    fig = Figure(figsize=(13, 4.5))
    axes = fig.subplots(1, 3)
    for value, points in curves.items():
        torque = np.array([abs(p["torque_Nm"]) for p in points]) * 1e3
        axes[0].plot(torque, [abs(p["omega_rad_s"]) for p in points], "o-", ms=3, label=value)
        axes[1].plot(torque, [100 * p["efficiency"] for p in points], "o-", ms=3, label=value)
        axes[2].plot(torque, [1e3 * p["output_power_W"] for p in points], "o-", ms=3, label=value)
    axes[0].set(xlabel="torque (mN·m)", ylabel="|speed| (rad/s)", title="speed–torque")
    axes[1].set(xlabel="torque (mN·m)", ylabel="efficiency (%)", title="efficiency–torque")
    axes[2].set(xlabel="torque (mN·m)", ylabel="output power (mW)", title="output power–torque")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(title=label, fontsize=8)
    return _save(fig, path)


def plot_grouped_bars(groups: Sequence[str], series: Mapping[str, Sequence[float]], ylabel: str, title: str,
                      path: Path, log: bool = True) -> Path:
    """Grouped bar chart: one group per entry of ``groups``, one bar per series."""
    fig = Figure(figsize=(9, 4.5))
    ax = fig.subplots()
    width = 0.8 / max(1, len(series))
    x = np.arange(len(groups))
    for k, (name, values) in enumerate(series.items()):
        ax.bar(x + (k - (len(series) - 1) / 2) * width, values, width, label=name)
    ax.set_xticks(x, groups)
    ax.set(ylabel=ylabel, title=title)
    if log:
        ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, path)


def plot_monte_carlo(outputs: Mapping[str, np.ndarray], ranks: Mapping[str, Mapping[str, float]], path: Path) -> Path:
    """Histograms of each output (top row) and its rank correlations with the inputs (bottom).

    Parameters
    ----------
    outputs : output name -> sample values (nm).
    ranks : output name -> {input key: Spearman ρ}.
    path : PNG to write.
    """
    n = len(outputs)
    fig = Figure(figsize=(4.2 * n, 7))
    axes = np.asarray(fig.subplots(2, n)).reshape(2, n)
    for k, (name, values) in enumerate(outputs.items()):
        finite = values[np.isfinite(values)]
        axes[0, k].hist(finite, bins=max(5, int(np.sqrt(finite.size)) + 1), color="tab:blue", alpha=0.8)
        axes[0, k].set(title=name, xlabel="amplitude (nm)", ylabel="samples")
        keys = list(ranks[name])
        rho = [ranks[name][key] for key in keys]
        axes[1, k].barh([key.split(".")[-1] for key in keys], rho,
                        color=["tab:red" if r > 0 else "tab:blue" for r in rho])
        axes[1, k].set(xlim=(-1, 1), xlabel="Spearman ρ")
        axes[1, k].tick_params(axis="y", labelsize=7)
    return _save(fig, path)


def plot_trends(summary: Sequence[Mapping[str, float]], label: str, path: Path) -> Path:
    """No-load speed, stall torque, peak efficiency and peak output power against the swept value."""
    values = [s["value"] for s in summary]
    fig = Figure(figsize=(10, 6.5))
    axes = fig.subplots(2, 2).ravel()
    panels = (("no_load_speed_rad_s", 1.0, "|no-load speed| (rad/s)"), ("stall_torque_Nm", 1e3, "|stall torque| (mN·m)"),
              ("max_efficiency", 100.0, "peak efficiency (%)"), ("max_output_power_W", 1e3, "peak output power (mW)"))
    for ax, (key, scale, ylabel) in zip(axes, panels):
        ax.plot(values, [abs(s[key]) * scale for s in summary], "o-")
        ax.set(xlabel=label, ylabel=ylabel)
        ax.grid(alpha=0.3)
    return _save(fig, path)


def _panel_grid(n: int, panel_height_in: float) -> tuple[Figure, np.ndarray]:
    """A figure of ``n`` panels, up to four a row, and its axes flattened."""
    columns = min(n, 4)
    rows = -(-n // columns)
    fig = Figure(figsize=(4.4 * columns, panel_height_in * rows))
    return fig, np.asarray(fig.subplots(rows, columns)).ravel()


def plot_bands(outputs: Mapping[str, Mapping[str, np.ndarray]], titles: Mapping[str, str],
               references: Mapping[str, Sequence[tuple[str, float, float]]], title: str, path: Path) -> Path:
    """Histograms of each output over the samples, one colour per group (case), on a log
    axis where the values span a decade, with the thesis's values as shaded bands.

    Parameters
    ----------
    outputs : output name -> {group: sample values}.
    titles : output name -> panel title.
    references : output name -> [(label, low, high)] drawn as bands (a line where low = high).
    title : figure title.
    path : PNG to write.
    """
    n = len(outputs)
    fig, axes = _panel_grid(n, 3.6)
    for ax, (name, groups) in zip(axes, outputs.items()):
        finite = np.concatenate([v[np.isfinite(v)] for v in groups.values()] or [np.array([])])
        refs = list(references.get(name, ()))
        span = np.concatenate([finite, np.array([v for r in refs for v in r[1:]])])
        log = span.size > 1 and span.min() > 0 and span.max() / span.min() >= 10
        if span.size == 0:
            ax.set_title(titles[name], fontsize=9)
            continue
        lo, hi = span.min(), span.max()
        bins = (np.geomspace(lo, hi, 16) if log else np.linspace(lo, hi, 16)) if hi > lo else 8
        for group, values in groups.items():
            ax.hist(values[np.isfinite(values)], bins=bins, histtype="step", lw=1.4, label=group)
        for k, (label, low, high) in enumerate(refs):
            colour = f"C{k + 5}"
            if high > low:
                ax.axvspan(low, high, color=colour, alpha=0.15, label=label)
            else:
                ax.axvline(low, color=colour, ls="--", lw=1.0, label=label)
        if log:
            ax.set_xscale("log")
        ax.set(ylabel="samples")
        ax.set_title(titles[name], fontsize=9)
        ax.legend(fontsize=6)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    return _save(fig, path)


def plot_tornado(ranks: Mapping[str, Mapping[str, float]], titles: Mapping[str, str], samples: int, title: str,
                 path: Path) -> Path:
    """Tornado charts: per output, each parameter's Spearman ρ, largest |ρ| on top, with
    the band |ρ| < 1.96/√(n − 1) that uncorrelated inputs fall in 95 % of the time.

    Parameters
    ----------
    ranks : output name -> {parameter key: ρ}.
    titles : output name -> panel title.
    samples : the n the correlations were computed from.
    title : figure title.
    path : PNG to write.
    """
    n = len(ranks)
    fig, axes = _panel_grid(n, 3.4)
    noise = 1.96 / np.sqrt(max(samples - 1, 1))
    for ax, (name, rho) in zip(axes, ranks.items()):
        keys = [key for key in rho if np.isfinite(rho[key])][::-1]
        values = [rho[key] for key in keys]
        ax.barh([key.split(".")[-1] for key in keys], values,
                color=["tab:red" if v > 0 else "tab:blue" for v in values])
        ax.axvspan(-noise, noise, color="0.8", alpha=0.5)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set(xlim=(-1, 1), xlabel="Spearman ρ")
        ax.set_title(titles[name], fontsize=9)
        ax.tick_params(axis="y", labelsize=7)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    return _save(fig, path)
