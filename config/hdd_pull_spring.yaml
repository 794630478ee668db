# trum_ros parameter file. SI units. Each value's comment says where it comes from
# (thesis table, equation or section, or "assumed" and why). Thesis: "Dynamic study of piezo
# driven arm in HDD" (NUS, 2015). Load with `trum simulate --config FILE`; override any key
# with `--set section.key=value`.
#
# The thesis's HDD actuator with the new flat pull spring (Table 4.5), perfect assembly,
# 100 V peak-to-peak per phase, 90° apart, no load. The default configuration.
name: hdd_pull_spring
stator:
  inner_radius_m: 0.0015  # assumed: hub clamp radius (Fig 4.4 fixes the stator at its centre)
  outer_radius_m: 0.0065  # assumed: 13 mm over 2.0 mm (plate 1.15 mm + teeth 0.85 mm): diameter/thickness = 6.5 (design brief)
  substrate_thickness_m: 0.0009  # assumed: chosen so the (0,4) mode computes near 120 kHz (Table 4.3: 122.5 kHz FEM)
  piezo_thickness_m: 0.00025  # assumed: typical TRUM PZT ring thickness
  substrate_density_kg_m3: 8000.0  # Table 4.1, stainless steel 304 (stator washer material; assumed for the stator)
  substrate_youngs_modulus_Pa: 193000000000.0  # Table 4.1, stainless steel 304
  substrate_poisson_ratio: 0.29  # Table 4.1, stainless steel 304
  piezo_density_kg_m3: 7800.0  # Table 4.2, PIC181
  piezo_c11_Pa: 152000000000.0  # Table 4.2, PIC181 c^E
  piezo_c12_Pa: 89100000000.0  # Table 4.2, PIC181 c^E
  piezo_c13_Pa: 85400000000.0  # Table 4.2, PIC181 c^E
  piezo_c33_Pa: 131000000000.0  # Table 4.2, PIC181 c^E
  piezo_c44_Pa: 28300000000.0  # Table 4.2, PIC181 c^E
  piezo_d31_C_N: -1.2e-10  # Table 4.2, PIC181 d
  piezo_d33_C_N: 2.65e-10  # Table 4.2, PIC181 d
  piezo_d15_C_N: 4.75e-10  # Table 4.2, PIC181 d
  piezo_eps11_rel: 1500.0  # Table 4.2, PIC181 eps^T
  piezo_eps33_rel: 1200.0  # Table 4.2, PIC181 eps^T
  nodal_diameters: 4  # Table 4.3 / Fig 4.11: the (0,4) travelling mode
  radial_basis_size: 6  # assumed: polynomial Ritz terms; 6 converges the (0,4) frequency to < 0.1 %
  quality_factor: 120.0  # assumed: loaded PZT stator Q; the thesis gives none. Sets ~1 µm wave amplitude at 100 Vpp
  modal_frequency_Hz: 0.0  # 0 = compute by Rayleigh–Ritz; > 0 gives the modal data directly (other motors)
  modal_mass_kg: 0.0  # only with modal_frequency_Hz > 0
  coupling_N_V: 0.0  # only with modal_frequency_Hz > 0: Y of (5.35) per phase
  capacitance_F: 0.0  # only with modal_frequency_Hz > 0: C_p of (5.41) per phase
  rim_slope_per_m: 0.0  # only with modal_frequency_Hz > 0: dR/dr at the tooth radius, per metre
teeth:
  count: 36  # assumed: the thesis gives no tooth count; 36 ≫ n + 1 keeps the perfect motor free of a drive line
  height_m: 0.00085  # assumed: amplifies the tip's tangential stroke (section 7.3.2); makes the stator 2.0 mm thick
  span_fraction: 0.7  # assumed: tooth angular span / tooth pitch (section 7.3.3 sweeps it)
  inner_radius_m: 0.005  # assumed: teeth on the outer rim of the stator
  outer_radius_m: 0.0065  # assumed: teeth reach the stator rim
  height_error_rms_m: 0.0  # imperfection: per-tooth height scatter (0 for the perfect motor)
  height_error_seed: 0  # seed of the per-tooth height scatter
  height_errors_m: []  # imperfection: explicit per-tooth height errors (overrides the scatter when not empty)
rotor:
  mass_kg: 0.003  # section 4.4: HDD actuator mass 3 g
  inertia_axial_kg_m2: 6e-07  # section 4.4: 600 g·mm²
  inertia_tilt_kg_m2: 3e-07  # assumed: flat axisymmetric rotor+arm, perpendicular-axis theorem I_tilt = I_axial/2
  com_height_m: 0.0005  # assumed: centre of mass 0.5 mm above the contact face
  face_cone_angle_rad: 0.0  # assumed flat face; a conical face (rotor cone, Table 4.1) has its slope here
  face_reference_radius_m: 0.00575  # radius where a conical face touches the undeformed tooth tips
  face_curvature_1_m: 0.0  # quadratic profile term z = c·(r − r_ref)²: any surface of revolution to 2nd order
  arm_length_m: 0.02  # chapter 6: nominal 20 mm moment arm to the tip
spring:
  preset: pull  # Table 4.5: 'pull' = new flat pull spring, 'cylinder' = cylinder spring
  axial_stiffness_N_m: -1.0  # Table 4.5 via preset (−1 = from preset)
  radial_stiffness_N_m: -1.0  # Table 4.5 via preset (−1 = from preset)
  angular_stiffness_Nm_rad: -1.0  # Table 4.5 via preset (−1 = from preset)
  damping_ratio: 0.02  # assumed: light structural damping of each spring mode
  preload_N: 1.0  # design brief: 1 N preload
contact:
  stiffness_N_m3: 2000000000000.0  # assumed: k_R = E/t of a friction layer, E = 0.2 GPa, t = 0.1 mm
  damping_Pa_s_m: 200000.0  # assumed: c_V with a contact damping time c_V/k_R = 0.1 µs (≈ 1/80 wave period)
  friction_coefficient: 0.3  # section 7.2: μ = 0.3
  slip_regularization_m_s: 0.002  # assumed: Coulomb regularisation speed, < 1 % of the crest speed; step-refinement tests show it converged
  nodes_radial: 3  # assumed: radial contact nodes per tooth (thesis: 40,000 nodes in all)
  nodes_per_tooth: 8  # assumed: circumferential contact nodes per tooth
drive:
  amplitude_A_V: 50.0  # design brief: 100 V peak-to-peak per phase
  amplitude_B_V: 50.0  # design brief: 100 V peak-to-peak per phase
  phase_rad: 1.5707963267948966  # 90° apart: pure travelling wave (3.5)
  frequency_Hz: 121000.0  # assumed: just below the (0,4) resonance (121.4 kHz free, ≈122 kHz in contact), as the thesis drives at 119 kHz below its 122.5 kHz mode (Tables 4.3, 6.2)
load:
  torque_z_Nm: 0.0  # no load
  bias_torque_x_Nm: 0.0  # imperfection: constant bias torque (Table 6.1 cases 3, 4)
  bias_torque_y_Nm: 0.0  # imperfection: constant bias torque (Table 6.1 cases 3, 4)
  force_x_N: 0.0  # external force
  force_y_N: 0.0  # external force
imperfection:
  initial_tilt_x_rad: 0.0  # chapter 6: initial tilt 1e-5 rad in the thesis cases
  initial_tilt_y_rad: 0.0  # chapter 6: initial tilt 1e-5 rad in the thesis cases
  radial_misalignment_m: 0.0  # spring anchor offset along x: rotor axis off the stator axis
  axial_clearance_m: 0.0  # free play of the axial spring (the preload still acts)
solver:
  steps_per_period: 36  # assumed: RK4 steps per drive period; step-refinement tests show < 1 % change at 2×
  output_decimation: 4  # integration steps per output sample: 36/4 = 9 samples per period (1.09 MHz)
  initial_spin_rad_s: 0.0  # rotor spin at t = 0
  prescribed_spin_rad_s: .nan  # NaN = free rotor; a number holds the spin at that speed (speed–torque points)
  steady_window_fraction: 0.5  # share of the run at its end used for steady-state means
averaged:
  time_step_s: 0.0002  # measured: the largest step of the step-size control while the rotor moves laterally, axially or in tilt (where the motion is smooth; the tilted cases run at 20–40 µs under the tolerance); per period a 1 kHz mode (the lateral ripple) keeps 96.5 % of its amplitude at 0.2 ms, 99.5 % at 0.1 ms; the agreement tests pass
  quiet_time_step_s: 0.001  # measured: the largest step while the rotor's lateral offset and tilt are still (their step error below 1e-4 of the tolerance: a perfect motor, by symmetry); the default motor's steady spin and axial position at 1 ms steps agree with 0.2 ms to 1e-6; the sim node's control period, so nothing is gained beyond it there
  tolerance: 0.01  # measured: local error per step (of the embedded first-order solution) as a fraction of each state's natural scale (averaged_kernel._error_scales); case 1's 3.3 kHz tilt whirl peaks 12 % below the resolved model's at 1e-2 and 1e-3, 40 % at 1e-1
  nodes_per_tooth: 1  # measured: the period averages of 1 and 8 circumferential nodes per tooth agree to 1e-5 (the wave-phase quadrature samples what the fine grid samples); radial nodes as contact.nodes_radial
  arc_points: 6  # measured: 6 and 16 Gauss points over each contact arc agree to 0.1 % in torque
  output_rate_Hz: 500000.0  # assumed: output samples per second; > 2× the drive frequency keeps the rebuilt drive line
