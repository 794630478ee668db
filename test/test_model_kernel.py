"""The numba kernel against the plain NumPy reference of the same equations."""

import numpy as np
import pytest

from conftest import params, run
from trum_ros.model import layout as L
from trum_ros.model.reference import rhs_reference
from trum_ros.model.resolved.rhs import rhs
from trum_ros.model.resolved.rk4 import empty_outputs, integrate_rk4
from trum_ros.model.system import DIVERGENCE_LIMITS, MotorSystem

CASES = {
    "flat, perfect": ("hdd_pull_spring", ()),
    "flat, tilt, bias, tooth errors, misalignment": (
        "thesis_case3", ("teeth.height_error_rms_m=20e-9", "imperfection.radial_misalignment_m=2e-6",
                         "load.torque_z_Nm=2e-4", "imperfection.axial_clearance_m=1e-8")),
    "conical face": ("hdd_cylinder_spring", ("rotor.face_cone_angle_rad=1e-4",)),
    "curved face, held spin": ("hdd_pull_spring", ("rotor.face_curvature_1_m=0.2",
                                                   "solver.prescribed_spin_rad_s=-50")),
    "bearing, on a crash stop": ("thesis_case3", ("support.bearing_radial_stiffness_N_m=4e6",
                                                  "support.bearing_tilt_stiffness_Nm_rad=20",
                                                  "support.stroke_rad=0.1")),
}

#: components compared on a common scale: modal, rotor translation, rotor rotation, energies
GROUPS = [slice(L.S_XI, L.S_POS), slice(L.S_POS, L.S_ANG), slice(L.S_ANG, L.S_PHASE),
          slice(L.S_PHASE, L.N_STATE)]


def _states(name, overrides):
    """States from a short run (wave built up, contacts changing), perturbed in every DOF."""
    system, result = run(name, overrides + ("solver.initial_spin_rad_s=-80",), 1.0e-3)
    rng = np.random.default_rng(1)
    picks = result.states[-40::8].copy()
    scale = np.zeros(L.N_STATE)
    scale[L.S_POS:L.S_POS + 2] = 1e-7
    scale[L.S_VEL:L.S_VEL + 3] = 1e-4
    scale[L.S_ANG:L.S_ANG + 2] = 1e-6
    scale[L.S_OMB:L.S_OMB + 2] = 1e-2
    return system, picks + rng.standard_normal(picks.shape) * scale


@pytest.mark.parametrize("case", CASES)
def test_rhs_matches_reference(case):
    system, states = _states(*CASES[case])
    dy, aux = np.empty(L.N_STATE), np.empty(L.N_AUX)
    touched = 0
    for y in states:
        rhs(y, system.packed, system.nodes.table, dy, aux)
        dy_ref, aux_ref = rhs_reference(y, system.packed, system.nodes.table)
        for group in GROUPS:
            ref = dy_ref[group]
            np.testing.assert_allclose(dy[group], ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max() + 1e-300)
        force_scale = max(1.0, np.abs(aux_ref).max())
        np.testing.assert_allclose(aux, aux_ref, rtol=1e-8, atol=1e-12 * force_scale)
        touched += aux_ref[L.A_CONTACTS]
    assert touched > 0, "the states must have nodes in contact"


def test_trajectories_agree():
    """0.1 ms (12 wave periods) of RK4 on both right-hand sides from the same state."""
    p = params("thesis_case3", "contact.nodes_per_tooth=3", "contact.nodes_radial=2",
               "teeth.height_error_rms_m=20e-9")
    system = MotorSystem.from_params(p)
    _, warm = run("thesis_case3", ("solver.initial_spin_rad_s=-80",), 1.0e-3)
    y0 = warm.states[-1].copy()
    dt, steps = system.time_step_s, int(round(1e-4 / system.time_step_s))
    out_y, out_aux = empty_outputs(1)
    y_numba = y0.copy()
    assert integrate_rk4(y_numba, system.packed, system.nodes.table, dt, steps, out_y, out_aux, DIVERGENCE_LIMITS) == 1

    def f(y):
        return rhs_reference(y, system.packed, system.nodes.table)[0]

    y = y0.copy()
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + dt / 2 * k1)
        k3 = f(y + dt / 2 * k2)
        k4 = f(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    scale = np.maximum(np.abs(y - y0), 1e-30)
    assert np.all(np.abs(y_numba - y) <= 1e-7 * scale + 1e-15), np.abs(y_numba - y) / scale
