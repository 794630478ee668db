"""The averaged model's contact on one sector of an m-fold symmetric motor: a centred,
untilted rotor meets the same contact on each sector, so one sector's nodes, turned through
the m sectors, give what all the nodes give (trum_ros.model.averaged.contact.rhs_averaged,
trum_ros.model.teeth.rotational_symmetry)."""

import numpy as np
import pytest

from conftest import params
from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.averaged.contact import rhs_averaged
from trum_ros.model.averaged.linearisation import N_STIFF
from trum_ros.model.resolved import ResolvedStepper
from trum_ros.model.layout import N_AUX_AVERAGED, N_STATE, P_SYMMETRY, S_ANG, S_OMB, S_POS, S_VEL

LATERAL = (S_POS, S_POS + 1, S_VEL, S_VEL + 1, S_ANG, S_ANG + 1, S_OMB, S_OMB + 1)


def _evaluate(stepper, y, symmetry=None):
    """(dy, aux, stiff) at ``y``; with ``symmetry`` in place of the motor's m."""
    P = stepper.system.packed.copy()
    if symmetry is not None:
        P[P_SYMMETRY] = symmetry
    dy, aux, stiff = np.empty(N_STATE), np.empty(N_AUX_AVERAGED), np.empty(N_STIFF)
    rhs_averaged(y, P, stepper.system.nodes.table, stepper.gauss_x, stepper.gauss_w, dy, aux, stiff)
    return dy, aux, stiff


def _states(name, *overrides):
    """Symmetric states of a config: driven from rest, 3 ms in; then 4 ms after a
    switch-off (the rotor sliding, the stator's friction-pumped wave building)."""
    stepper = AveragedStepper(params(name, *overrides))
    stepper.advance(3e-3)
    driven = stepper.state.copy()
    p = stepper.params
    stepper.set_drive(DriveCommand.off(p.drive.frequency_Hz, p.drive.phase_rad))
    stepper.advance(4e-3)
    return stepper, (driven, stepper.state.copy())


@pytest.mark.parametrize("name, overrides, m", [
    ("hdd_pull_spring", (), 4),
    ("hdd_pull_spring", ("solver.initial_spin_rad_s=-70",), 4),
    ("hdd_cylinder_spring", (), 4),
    ("usr60_class", (), 9),
    # a coned face: the point-by-point path (averaged.contact._contact_means)
    ("hdd_pull_spring", ("rotor.face_cone_angle_rad=2e-4",), 4),
])
def test_one_sector_gives_the_whole_contact(name, overrides, m):
    stepper, states = _states(name, *overrides)
    assert stepper.system.packed[P_SYMMETRY] == m
    for y in states:
        assert all(y[i] == 0.0 for i in LATERAL)  # the rotor stayed centred and untilted
        sector, whole = _evaluate(stepper, y), _evaluate(stepper, y, symmetry=1)
        for got, want, what in zip(sector, whole, ("rates", "period means", "linearisation")):
            # entries the symmetry makes 0 are the whole contact's rounding (lateral force
            # ≈ 1e-17 of the axial), 0 on the sector; the rest agree to rounding
            size = np.abs(want).max()
            kept = np.abs(want) > 1e-9 * size
            np.testing.assert_allclose(got[kept], want[kept], rtol=1e-9, err_msg=what)
            assert np.abs(got[~kept]).max(initial=0.0) <= 1e-9 * size, what
        dy = sector[0]
        assert all(dy[i] == 0.0 for i in LATERAL)  # exactly: it stays so


def test_a_rotor_off_the_axis_takes_every_node():
    """Off the axis (1 nm) or tilted (1 nrad) the motor is not symmetric: the evaluation is
    the whole contact's, bit for bit."""
    stepper, (driven, _) = _states("hdd_pull_spring")
    for index, offset in ((S_POS, 1e-9), (S_ANG + 1, 1e-9), (S_OMB, 1e-6)):
        y = driven.copy()
        y[index] += offset
        for got, want in zip(_evaluate(stepper, y), _evaluate(stepper, y, symmetry=1)):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("overrides, m", [
    ((), 4),                                    # 36 teeth, the (0,4) mode
    (("teeth.count=30",), 1),                   # gcd(30, 4) = 2: not used
    (("teeth.count=32",), 4),
    (("teeth.height_error_rms_m=1e-12",), 1),   # any height error breaks it
    (("teeth.height_error_rms_m=1e-9", "teeth.height_error_seed=3"), 1),
])
def test_the_symmetry_is_found_in_the_node_table(overrides, m):
    assert AveragedStepper(params("hdd_pull_spring", *overrides)).system.packed[P_SYMMETRY] == m


def test_a_run_on_one_sector_is_the_run_on_every_node_while_driven():
    """20 ms from rest, driven: the same spin, lift and tip motion to rounding; the whole
    contact's rounding leaves the rotor off the axis by ≈ 1e-19 m, the sector exactly on it."""
    runs = []
    for m in (4, 1):
        stepper = AveragedStepper(params())
        stepper.system.packed[P_SYMMETRY] = m
        runs.append(stepper.advance(20e-3))
    sector, whole = runs
    np.testing.assert_allclose(sector.angular_velocity_rad_s[:, 2], whole.angular_velocity_rad_s[:, 2], rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(sector.position_m[:, 2], whole.position_m[:, 2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(sector.theta_z_rad, whole.theta_z_rad, rtol=0, atol=1e-12)
    assert np.abs(sector.position_m[:, :2]).max() == 0.0 and np.abs(sector.tilt_rad).max() == 0.0
    assert 0.0 < np.abs(whole.position_m[:, :2]).max() < 1e-17


def test_switched_off_the_perfect_motor_stays_flat_and_spins_down_as_the_resolved_one():
    """Driven 20 ms, 5 ms under 0.3 mN·m, then 15 ms switched off: the resolved model's
    rounding-level tilt (≈ 5e-18 rad) does not grow, and on one sector the averaged model
    has none. Measured: spin at the end −22.107 rad/s resolved, −21.987 averaged (0.5 %);
    over every node the averaged model's own rounding (1.6e-17 rad) grew into the
    switch-off flutter (1.7e-4 rad, 1.3 µm, −21.214 rad/s: 4 % off)."""
    ends = []
    for stepper_class in (ResolvedStepper, AveragedStepper):
        p = params()
        stepper = stepper_class(p)
        stepper.advance(20e-3)
        stepper.set_load(LoadCommand(0.3e-3))
        stepper.advance(5e-3)
        stepper.set_load(LoadCommand())
        stepper.set_drive(DriveCommand.off(p.drive.frequency_Hz, p.drive.phase_rad))
        tr = stepper.advance(15e-3)
        ends.append(tr)
    resolved, averaged = ends
    assert np.abs(resolved.tilt_rad).max() < 1e-15 and np.abs(resolved.position_m[:, :2]).max() < 1e-18
    assert np.abs(averaged.tilt_rad).max() == 0.0 and np.abs(averaged.position_m[:, :2]).max() == 0.0
    assert averaged.angular_velocity_rad_s[-1, 2] == pytest.approx(resolved.angular_velocity_rad_s[-1, 2], rel=0.02)
