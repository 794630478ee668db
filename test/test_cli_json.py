"""`trum simulate --json` prints strict JSON (no NaN): with the drive off, as a generator and
under a lateral force; the efficiency is shaft power over input power while motoring only."""

import json

import pytest

from trum_ros.cli import main


def _strict(text: str) -> dict:
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")
    return json.loads(text, parse_constant=refuse)


def _summary(tmp_path, capsys, *overrides: str) -> dict:
    sets = [arg for o in overrides for arg in ("--set", o)]
    code = main(["simulate", "--model", "averaged", "--duration", "0.005", "--out", str(tmp_path / "x.mcap"),
                 "--quiet", "--json", *sets])
    assert code == 0
    return _strict(capsys.readouterr().out)["steady"]


def test_drive_off_has_no_efficiency(tmp_path, capsys):
    steady = _summary(tmp_path, capsys, "drive.amplitude_A_V=0", "drive.amplitude_B_V=0")
    assert steady["input_power_W"] == 0.0
    assert steady["efficiency"] is None


def test_a_generator_has_no_efficiency(tmp_path, capsys):
    """Held faster than its no-load speed the motor is driven: the shaft delivers power."""
    steady = _summary(tmp_path, capsys, "solver.prescribed_spin_rad_s=-400")
    assert steady["shaft_power_W"] < 0.0
    assert steady["efficiency"] is None


def test_a_lateral_force_does_no_output_work(tmp_path, capsys):
    """The spring's lateral transient under a side load is not output power."""
    steady = _summary(tmp_path, capsys, "load.force_y_N=-45")
    assert steady["shaft_power_W"] == pytest.approx(0.0, abs=1e-12)
    assert steady["efficiency"] == pytest.approx(0.0, abs=1e-12)


def test_motoring_efficiency_is_shaft_over_input_power(tmp_path, capsys):
    steady = _summary(tmp_path, capsys, "solver.prescribed_spin_rad_s=-50")
    assert steady["shaft_power_W"] > 0.0
    assert steady["efficiency"] == pytest.approx(steady["shaft_power_W"] / steady["input_power_W"])
    assert 0.0 < steady["efficiency"] < 1.0
