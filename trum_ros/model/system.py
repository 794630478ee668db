"""One motor assembled from its parameters: packed arrays for the kernels, initial state,
stored energy and the conversion of raw samples to a :class:`Trajectory`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.divergence import DEFAULT_STATOR_RADIUS_M, check_static_deflections, divergence_limits
from trum_ros.model.params import ModelParams
from trum_ros.model.outputs import output_columns, split_quasi_static
from trum_ros.model.spring import SpringModel, build_spring, with_bearing
from trum_ros.model.stator import StatorModel, build_stator
from trum_ros.model.teeth import ContactNodes, build_nodes, node_block_length, rotational_symmetry
from trum_ros.model.trajectory import Trajectory

#: The run stops when the state leaves these bounds: |ξ|, lateral or axial offset, tilt
#: (the default motor's; :attr:`MotorSystem.limits` holds a motor's own).
DIVERGENCE_LIMITS = divergence_limits(DEFAULT_STATOR_RADIUS_M)


@dataclass
class MotorSystem:
    """Parameters, derived models and packed arrays of one motor."""

    params: ModelParams
    stator: StatorModel
    spring: SpringModel  #: the spring with the bearing in parallel (:func:`with_bearing`)
    nodes: ContactNodes
    packed: np.ndarray
    tip_memory: np.ndarray = field(default_factory=lambda: np.full(7, np.nan))
    """The arm tip's quasi-static filter between chunks (:func:`split_quasi_static`)."""

    @classmethod
    def from_params(cls, params: ModelParams) -> "MotorSystem":
        stator = build_stator(params.stator, params.teeth)
        spring = with_bearing(build_spring(params.spring, params.rotor), params.support, params.rotor)
        nodes = build_nodes(stator, params.teeth, params.contact)
        check_static_deflections(params, spring.radial_stiffness_N_m, float(nodes.row("area").sum()),
                                 divergence_limits(params.stator.outer_radius_m))
        packed = pack(params, stator, spring)
        packed[L.P_NODE_BLOCK] = node_block_length(nodes.table, stator.n)
        packed[L.P_SYMMETRY] = rotational_symmetry(nodes.table, stator.n, params.teeth.count)
        return cls(params, stator, spring, nodes, packed)

    @property
    def limits(self) -> np.ndarray:
        """The bounds a run of this motor stops at (|ξ|, lateral and axial offset, tilt)."""
        return divergence_limits(self.params.stator.outer_radius_m)

    @property
    def time_step_s(self) -> float:
        """RK4 step: ``solver.steps_per_period`` steps per period of the drive now in force."""
        return 2 * math.pi / (self.packed[L.P_OMEGA] * self.params.solver.steps_per_period)

    def set_drive(self, drive: DriveCommand) -> None:
        """Change the drive command (takes effect at the next step; the phase stays continuous)."""
        self.packed[[L.P_VA, L.P_VB, L.P_PHI, L.P_OMEGA]] = (drive.amplitude_A_V, drive.amplitude_B_V,
                                                              drive.phase_rad, 2 * math.pi * drive.frequency_Hz)

    def set_load(self, load: LoadCommand) -> None:
        """Change the external wrench on the rotor."""
        self.packed[[L.P_LOAD_TZ, L.P_BIAS_X, L.P_BIAS_Y, L.P_FORCE_X, L.P_FORCE_Y]] = (
            load.torque_z_Nm, load.bias_x_Nm, load.bias_y_Nm, load.force_x_N, load.force_y_N)

    def reset_outputs(self) -> None:
        """Start the arm tip's quasi-static part afresh at the next sample (a stepper's reset)."""
        self.tip_memory[:] = np.nan

    def initial_state(self) -> np.ndarray:
        """Rotor at rest, pressed into the friction layer of the still stator until the
        contact carries the preload; initial tilt and spin from the parameters."""
        p = self.params
        y = np.zeros(L.N_STATE)
        sink = self.preload_sink_m()
        y[L.S_POS + 0] = p.imperfection.radial_misalignment_m
        y[L.S_POS + 2] = p.rotor.com_height_m - sink
        y[L.S_ANG + 0] = p.imperfection.initial_tilt_x_rad
        y[L.S_ANG + 1] = p.imperfection.initial_tilt_y_rad
        spin = p.solver.prescribed_spin_rad_s if math.isfinite(p.solver.prescribed_spin_rad_s) else p.solver.initial_spin_rad_s
        y[L.S_OMB + 2] = spin
        return y

    def preload_sink_m(self) -> float:
        """How far the still rotor's face sinks below the tooth tips that it touches first
        for the contact layer to carry the preload: on a flat face the preload over k_R and
        the whole tip area; on a cone or curved face the nodes touch in turn as it sinks."""
        P = self.packed
        s = self.nodes.row("r") - P[L.P_RHO_REF]
        face = P[L.P_CONE] * s + P[L.P_CURV] * s * s  # the face's height above z = −h at each node
        order = np.argsort(face)
        depth, area = face[order] - face[order[0]], self.nodes.row("area")[order]
        # the layer's force k_R·Σ dA·(sink − depth) over the nodes deeper than the sink is
        # piecewise linear in it: find the piece that carries the preload
        kc, preload = P[L.P_K_CONTACT], self.spring.preload_N
        carried = kc * (np.cumsum(area) * depth - np.cumsum(area * depth))  # at a sink of depth[k]
        k = int(np.searchsorted(carried, preload, side="right")) - 1
        touching = float(area[:k + 1].sum())
        return float(depth[k] + (preload - carried[k]) / (kc * touching) + face[order[0]])

    def stored_energy_J(self, y: np.ndarray, elastic_contact_J: float) -> float:
        """Kinetic and potential energy of stator modes, rotor, spring (and bearing), crash
        stops, contact layer and the electrode capacitance."""
        P = self.packed
        xi, xid = y[L.S_XI:L.S_XI + 2], y[L.S_XID:L.S_XID + 2]
        stator = 0.5 * P[L.P_MODAL_M] * xid @ xid + 0.5 * P[L.P_MODAL_K] * xi @ xi
        V = y[L.S_VEL:L.S_VEL + 3]
        wb = y[L.S_OMB:L.S_OMB + 3]
        J = np.array([P[L.P_I_TILT], P[L.P_I_TILT], P[L.P_I_AXIAL]])
        rotor = 0.5 * P[L.P_MASS] * V @ V + 0.5 * wb @ (J * wb)
        X = y[L.S_POS:L.S_POS + 3]
        a, b = y[L.S_ANG], y[L.S_ANG + 1]
        dz = X[2] - P[L.P_H_COM]
        dz_eff = math.copysign(max(abs(dz) - 0.5 * P[L.P_CLEARANCE], 0.0), dz)
        spring = (0.5 * P[L.P_KR] * ((X[0] - P[L.P_MISALIGN]) ** 2 + X[1] ** 2) + 0.5 * P[L.P_KZ] * dz_eff ** 2
                  + P[L.P_PRELOAD] * dz + 0.5 * P[L.P_KA] * (a * a + b * b))
        half = P[L.P_STOP_HALF]
        stop = 0.5 * P[L.P_STOP_K] * max(abs(y[L.S_ANG + 2]) - half, 0.0) ** 2 if half > 0 else 0.0
        psi = y[L.S_PHASE]
        v = np.array([P[L.P_VA] * math.cos(psi), P[L.P_VB] * math.cos(psi + P[L.P_PHI])])
        capacitor = 0.5 * P[L.P_CAP] * v @ v
        return float(stator + rotor + spring + stop + elastic_contact_J + capacitor)

    def trajectory(self, t_s: np.ndarray, states: np.ndarray, aux: np.ndarray) -> Trajectory:
        """Convert raw state and auxiliary samples to output quantities (columns of ``states``
        and ``aux`` are taken as views: the caller hands them over)."""
        states, aux = np.ascontiguousarray(states), np.ascontiguousarray(aux)
        columns = output_columns(states, aux, self.packed, *self.output_constants)
        return self.trajectory_from_columns(t_s, states, aux, columns)

    @property
    def output_constants(self) -> tuple[float, float]:
        """The arm length and the node count that :func:`output_columns` takes."""
        return self.params.rotor.arm_length_m, float(self.nodes.count)

    def trajectory_from_columns(self, t_s: np.ndarray, states: np.ndarray, aux: np.ndarray,
                                columns: tuple[np.ndarray, ...]) -> Trajectory:
        """:meth:`trajectory` with the :func:`output_columns` of ``states`` and ``aux`` given; the
        arm tip's deviation is split into its quasi-static part and the vibration about it,
        continuing the previous call's filter (the calls follow the run chunk by chunk)."""
        quaternion, omega, tip, vibration, voltage, current, input_power, output_power, contact_share = columns
        quasi_static = split_quasi_static(t_s, vibration, self.tip_memory)
        return Trajectory(
            t_s=t_s,
            modal_m=states[:, L.S_XI:L.S_XI + 2],
            modal_velocity_m_s=states[:, L.S_XID:L.S_XID + 2],
            position_m=states[:, L.S_POS:L.S_POS + 3],
            velocity_m_s=states[:, L.S_VEL:L.S_VEL + 3],
            quaternion_xyzw=quaternion,
            tilt_rad=states[:, L.S_ANG:L.S_ANG + 2],
            theta_z_rad=states[:, L.S_ANG + 2],
            angular_velocity_rad_s=omega,
            arm_tip_position_m=tip,
            arm_tip_vibration_m=vibration,
            arm_tip_quasi_static_m=quasi_static,
            voltage_V=voltage,
            current_A=current,
            input_power_W=input_power,
            output_power_W=output_power,
            contact_fraction=contact_share,
            motor_torque_Nm=aux[:, L.A_MOMENT + 2],
            contact_force_N=aux[:, L.A_FORCE:L.A_FORCE + 3],
            contact_moment_Nm=aux[:, L.A_MOMENT:L.A_MOMENT + 3],
            drive_frequency_Hz=np.full(states.shape[0], self.packed[L.P_OMEGA] / (2 * math.pi)),
        )


def pack(p: ModelParams, stator: StatorModel, spring: SpringModel) -> np.ndarray:
    """Pack everything the kernels read into one float vector (indices in ``layout``)."""
    P = np.zeros(L.N_PARAMS)
    P[L.P_N] = stator.n
    P[L.P_MODAL_M] = stator.modal_mass_kg
    P[L.P_MODAL_K] = stator.modal_stiffness_N_m
    P[L.P_MODAL_C] = stator.modal_damping_N_s_m
    P[L.P_COUPLING] = stator.coupling_N_V
    P[L.P_CAP] = stator.capacitance_F
    P[L.P_VA], P[L.P_VB], P[L.P_PHI] = p.drive.amplitude_A_V, p.drive.amplitude_B_V, p.drive.phase_rad
    P[L.P_OMEGA] = 2 * math.pi * p.drive.frequency_Hz
    P[L.P_MASS] = p.rotor.mass_kg
    P[L.P_I_TILT] = p.rotor.inertia_tilt_kg_m2
    P[L.P_I_AXIAL] = p.rotor.inertia_axial_kg_m2
    P[L.P_H_COM] = p.rotor.com_height_m
    P[L.P_CONE] = math.tan(p.rotor.face_cone_angle_rad)
    P[L.P_RHO_REF] = p.rotor.face_reference_radius_m
    P[L.P_CURV] = p.rotor.face_curvature_1_m
    P[L.P_KZ], P[L.P_KR], P[L.P_KA] = spring.axial_stiffness_N_m, spring.radial_stiffness_N_m, spring.angular_stiffness_Nm_rad
    P[L.P_CZ], P[L.P_CR], P[L.P_CA] = spring.axial_damping_N_s_m, spring.radial_damping_N_s_m, spring.angular_damping_Nm_s_rad
    P[L.P_PRELOAD] = spring.preload_N
    P[L.P_MISALIGN] = p.imperfection.radial_misalignment_m
    P[L.P_CLEARANCE] = p.imperfection.axial_clearance_m
    P[L.P_K_CONTACT] = p.contact.stiffness_N_m3
    P[L.P_C_CONTACT] = p.contact.damping_Pa_s_m
    P[L.P_MU] = p.contact.friction_coefficient
    P[L.P_SLIP_REG] = p.contact.slip_regularization_m_s
    P[L.P_LOAD_TZ] = p.load.torque_z_Nm
    P[L.P_BIAS_X], P[L.P_BIAS_Y] = p.load.bias_torque_x_Nm, p.load.bias_torque_y_Nm
    P[L.P_FORCE_X], P[L.P_FORCE_Y] = p.load.force_x_N, p.load.force_y_N
    P[L.P_HOLD_SPIN] = 1.0 if math.isfinite(p.solver.prescribed_spin_rad_s) else 0.0
    P[L.P_FACE_FLOOR] = face_floor_m(p)
    P[L.P_STOP_HALF] = 0.5 * p.support.stroke_rad
    P[L.P_STOP_K] = p.support.stop_stiffness_Nm_rad
    P[L.P_STOP_C] = 2 * p.support.stop_damping_ratio * math.sqrt(p.support.stop_stiffness_Nm_rad * p.rotor.inertia_axial_kg_m2)
    return P


def face_floor_m(p: ModelParams) -> float:
    """Lowest height of the rotor face (body frame) over the radii a node can reach.

    Nodes lie on [teeth.inner_radius_m, teeth.outer_radius_m]; the rotor may move laterally
    up to the divergence limit, so the band is widened by that much. A node below this
    floor cannot touch the face, which is the kernel's cheap first test.
    """
    margin = divergence_limits(p.stator.outer_radius_m)[1]
    cone, curv, ref = math.tan(p.rotor.face_cone_angle_rad), p.rotor.face_curvature_1_m, p.rotor.face_reference_radius_m
    lo, hi = max(p.teeth.inner_radius_m - margin, 0.0), p.teeth.outer_radius_m + margin
    candidates = [lo, hi]
    if curv != 0.0 and lo <= ref - cone / (2 * curv) <= hi:
        candidates.append(ref - cone / (2 * curv))  # vertex of the parabola
    profile = np.array([-p.rotor.com_height_m + cone * (r - ref) + curv * (r - ref) ** 2 for r in candidates])
    return float(profile.min()) - 1e-12
