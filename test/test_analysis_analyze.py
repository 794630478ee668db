"""`trum analyze` on a synthetic log whose sinusoids are known."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trum_ros.analysis.peaks import CHANNELS, peak_table
from trum_ros.cli import main
from trum_ros.io.trajectory_log import write_trajectory
from trum_ros.model.outputs import quaternions_xyzw
from trum_ros.model.reference import rotation_matrix
from trum_ros.model.trajectory import Trajectory

F_DRIVE = 121e3
RATE = 9 * F_DRIVE
DURATION = 0.012
SPIN = -100.0
#: channel -> [(frequency Hz, amplitude in the channel's unit)]: one rippling line each,
#: a drive line on some, an extra line on a few (thesis Tables 6.2-6.5 style).
LINES = {
    "theta_x": [(1165.5, 0.3), (30_930.0, 0.05)],
    "theta_y": [(1165.5, 1.5), (F_DRIVE, 0.002)],
    "theta_z": [(700.0, 0.8)],
    "x": [(1165.5, 54.72), (F_DRIVE, 1.79), (60_000.0, 3.0)],
    "y": [(1165.5, 9.51), (F_DRIVE, 0.0264)],
    "z": [(383.85, 2.0), (F_DRIVE, 6.7)],
    "tip_x": [(383.85, 220.0), (F_DRIVE, 1.184)],
    "tip_y": [(383.85, 37.45)],
    "tip_z": [(2500.0, 5.0), (F_DRIVE, 6.58), (128_000.0, 0.7)],
}


def _signal(t: np.ndarray, name: str, scale: float) -> np.ndarray:
    rng = np.random.default_rng(len(name))
    return sum(a / scale * np.cos(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi)) for f, a in LINES[name])


def synthetic_trajectory() -> Trajectory:
    t = np.arange(int(DURATION * RATE)) / RATE
    n = t.size
    scale = {c.name: c.scale for c in CHANNELS}
    sig = {name: _signal(t, name, scale[name]) for name in LINES}
    tilt = np.column_stack([sig["theta_x"], sig["theta_y"]])
    theta_z = SPIN * t + sig["theta_z"]
    position = np.column_stack([sig["x"], sig["y"], 0.5e-3 + sig["z"]])
    rot = rotation_matrix(tilt[:, 0], tilt[:, 1], theta_z)
    zeros3 = np.zeros((n, 3))
    return Trajectory(
        t_s=t, modal_m=np.column_stack([np.cos(2 * np.pi * F_DRIVE * t), np.sin(2 * np.pi * F_DRIVE * t)]) * 1e-6,
        modal_velocity_m_s=np.zeros((n, 2)), position_m=position, velocity_m_s=zeros3,
        quaternion_xyzw=quaternions_xyzw(rot), tilt_rad=tilt, theta_z_rad=theta_z,
        angular_velocity_rad_s=np.column_stack([np.zeros(n), np.zeros(n), np.full(n, SPIN)]),
        arm_tip_position_m=zeros3, arm_tip_quasi_static_m=zeros3,
        arm_tip_vibration_m=np.column_stack([sig["tip_x"], sig["tip_y"], sig["tip_z"]]),
        voltage_V=np.zeros((n, 2)), current_A=np.zeros((n, 2)), input_power_W=np.full(n, 1.2),
        output_power_W=np.full(n, 0.12), contact_fraction=np.full(n, 0.5), motor_torque_Nm=np.full(n, -1.2e-3),
        contact_force_N=zeros3, contact_moment_Nm=zeros3, drive_frequency_Hz=np.full(n, F_DRIVE))


@pytest.fixture(scope="module")
def synthetic_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("analyze") / "synthetic.mcap"
    write_trajectory(path, synthetic_trajectory(), waveform_batch=500)
    return path


def _check_lines(peaks: dict) -> None:
    for name, lines in LINES.items():
        row = peaks[name]
        ripple_lines = [(f, a) for f, a in lines if 100 <= f <= 3000]
        f_ripple, a_ripple = ripple_lines[0]
        assert row["ripple"]["frequency_Hz"] == pytest.approx(f_ripple, rel=2e-3), name
        assert row["ripple"]["amplitude"] == pytest.approx(a_ripple, rel=0.03), name
        assert not row["ripple"]["at_band_edge"], name
        drive = [a for f, a in lines if f == F_DRIVE]
        if drive:
            assert row["drive_line_amplitude"] == pytest.approx(drive[0], rel=0.02), name
        else:
            assert row["drive_line_amplitude"] < 1e-3 * a_ripple, name
        for f, a in lines:
            if f != F_DRIVE and not 100 <= f <= 3000:
                match = [p for p in row["other_peaks"] if p["frequency_Hz"] == pytest.approx(f, rel=2e-3)]
                assert match, (name, f, row["other_peaks"])
                assert match[0]["amplitude"] == pytest.approx(a, rel=0.05), (name, f)


def test_analyze_json_finds_the_known_lines(synthetic_log, capsys):
    assert main(["analyze", str(synthetic_log), "--start", "0", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["drive_frequency_Hz"] == pytest.approx(F_DRIVE)
    assert result["means"]["omega_z_rad_s"] == pytest.approx(SPIN)
    assert result["means"]["efficiency"] == pytest.approx(0.1)
    assert not result["tip_from_waveform"]
    _check_lines(result["peaks"])


def test_analyze_of_a_decimated_log_takes_the_tip_drive_line_from_the_waveform(tmp_path, capsys):
    path = tmp_path / "decimated.mcap"
    write_trajectory(path, synthetic_trajectory(), decimate=9, waveform_batch=1000)
    assert main(["analyze", str(path), "--start", "0", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["tip_from_waveform"]
    assert result["peaks"]["tip_z"]["drive_line_amplitude"] == pytest.approx(6.58, rel=0.02)
    assert result["peaks"]["x"]["drive_line_amplitude"] is None  # above the decimated Nyquist
    assert result["peaks"]["x"]["ripple"]["amplitude"] == pytest.approx(54.72, rel=0.03)


def test_analyze_table_and_plots(synthetic_log, tmp_path, capsys):
    assert main(["analyze", str(synthetic_log), "--plots", str(tmp_path / "plots")]) == 0
    out = capsys.readouterr().out
    assert "ripple (100-3000 Hz)" in out and "drive line 121.00 kHz" in out
    assert "efficiency 10.00 %" in out
    for line in out.splitlines():
        if line.startswith("x "):
            assert "1165.5 Hz" in line and "54.7" in line and "1.79" in line
    written = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert written == sorted([f"{c.name}.png" for c in CHANNELS] + ["xy_trajectory.png", "speed_and_stator.png"])
    assert all((tmp_path / "plots" / name).read_bytes()[:4] == b"\x89PNG" for name in written)


def test_a_band_edge_maximum_is_flagged_not_taken_for_a_ripple():
    """A settling drift and a line just above the band leak into it; the band's maximum
    then sits at an edge, which the table marks instead of calling it a rippling line."""
    from trum_ros.analysis.peaks import CHANNEL_BY_NAME, channel_peaks

    traj = synthetic_trajectory()
    t = traj.t_s
    for drift in (5e-9 * np.exp(-t / 2e-3), 40e-9 * np.cos(2 * np.pi * 3300.0 * t)):
        traj.position_m[:, 2] = 0.5e-3 + drift
        row = channel_peaks(traj, CHANNEL_BY_NAME["z"], F_DRIVE)
        assert row.ripple_at_edge


def test_peak_table_in_memory_matches_the_log(synthetic_log):
    rows = {row.channel: row for row in peak_table(synthetic_trajectory())}
    assert rows["tip_x"].ripple.amplitude == pytest.approx(220.0, rel=0.03)
    assert rows["theta_y"].unit == "µrad" and rows["x"].unit == "nm"


def test_analyze_rejects_a_missing_log(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "none.mcap")]) == 2
    assert "no such file" in capsys.readouterr().err
