# trum_ros parameter file: the default motor, every parameter at its default (SI units).
# Generated from trum_ros/model/params.py by default_config_yaml(); edit the defaults there.
# Each value has, above it, what it means and its unit, and beside it where it comes from
# (thesis table, equation or section, or "assumed" and why). Thesis: "Dynamic study of piezo
# driven arm in HDD" (NUS, 2015). The other configs are overlays: they list only the keys that
# differ from these. Load with `trum simulate --config FILE`; override any key with
# `--set section.key=value`.
#
# The thesis's HDD actuator with the new flat pull spring (Table 4.5), perfect assembly,
# 100 V peak-to-peak per phase, 90° apart, no load.
name: hdd_pull_spring
stator:  # Annular stator: metal substrate with a PZT ring bonded underneath, clamped at the hub.
  # inner radius of the annular stator, where the hub clamps it [m]
  inner_radius_m: 0.0015  # assumed: Fig 4.4 fixes the stator at its centre
  # outer radius of the stator [m]
  outer_radius_m: 0.0065  # assumed: 13 mm over 2.0 mm (plate 1.365 mm + teeth 0.635 mm): diameter/thickness = 6.5 (design brief, chapter 8)
  # thickness of the metal substrate plate [m]
  substrate_thickness_m: 0.001115  # assumed: the one dimension fitted: with the teeth's inertia it puts the (0,4) mode at 121.4 kHz, 1 % below Table 4.3's 122.5 kHz FEM (133 kHz measured; 1.20 mm would give 134 kHz)
  # thickness of the PZT ring bonded under the substrate [m]
  piezo_thickness_m: 0.00025  # assumed: typical TRUM PZT ring thickness
  # density of the substrate [kg/m³]
  substrate_density_kg_m3: 8000.0  # Table 4.1, stainless steel 304 (stator washer material; assumed for the stator)
  # Young's modulus of the substrate [Pa]
  substrate_youngs_modulus_Pa: 193000000000.0  # Table 4.1, stainless steel 304
  # Poisson's ratio of the substrate [1]
  substrate_poisson_ratio: 0.29  # Table 4.1, stainless steel 304
  # density of the PZT [kg/m³]
  piezo_density_kg_m3: 7800.0  # Table 4.2, PIC181
  # PZT elastic stiffness c11 at constant field [Pa]
  piezo_c11_Pa: 152000000000.0  # Table 4.2, PIC181 c^E
  # PZT elastic stiffness c12 at constant field [Pa]
  piezo_c12_Pa: 89100000000.0  # Table 4.2, PIC181 c^E
  # PZT elastic stiffness c13 at constant field [Pa]
  piezo_c13_Pa: 85400000000.0  # Table 4.2, PIC181 c^E
  # PZT elastic stiffness c33 at constant field [Pa]
  piezo_c33_Pa: 131000000000.0  # Table 4.2, PIC181 c^E
  # PZT shear stiffness c44 at constant field [Pa]
  piezo_c44_Pa: 28300000000.0  # Table 4.2, PIC181 c^E
  # PZT piezoelectric charge constant d31 (in-plane strain per field across the thickness) [C/N]
  piezo_d31_C_N: -1.2e-10  # Table 4.2, PIC181 d
  # PZT piezoelectric charge constant d33 (thickness strain per field across the thickness) [C/N]
  piezo_d33_C_N: 2.65e-10  # Table 4.2, PIC181 d
  # PZT piezoelectric charge constant d15 (shear; the range: up to a PMN-PT crystal's, as d31, d33) [C/N]
  piezo_d15_C_N: 4.75e-10  # Table 4.2, PIC181 d
  # PZT relative permittivity ε11 at constant stress [1]
  piezo_eps11_rel: 1500.0  # Table 4.2, PIC181 eps^T
  # PZT relative permittivity ε33 at constant stress [1]
  piezo_eps33_rel: 1200.0  # Table 4.2, PIC181 eps^T
  # nodal diameters n of the travelling wave's modes (3.1–3.2) [1]
  nodal_diameters: 4  # Table 4.3 / Fig 4.11: the (0,4) travelling mode
  # polynomial terms of the Rayleigh–Ritz radial shape R(r) [1]
  radial_basis_size: 6  # assumed: 6 converges the (0,4) frequency to < 0.1 %
  # quality factor Q of the stator's mode (sets the modal damping) [1]
  # plausible [50, 500] (log): PZT-on-steel stators pressed by a rotor: Q ≈ 50–500 (free ones 500–2000); the thesis gives none
  quality_factor: 120.0  # assumed: loaded PZT stator Q; the thesis gives none. Sets ~1 µm wave amplitude at 100 Vpp
  # natural frequency of the mode given directly (another motor); 0: computed by Rayleigh–Ritz from the geometry and materials [Hz]
  modal_frequency_Hz: 0.0  # 0: this motor is computed
  # modal mass of the mode given directly (with modal_frequency_Hz > 0) [kg]
  modal_mass_kg: 0.0  # unused while modal_frequency_Hz = 0
  # electromechanical coupling Y of (5.35) per phase (with modal_frequency_Hz > 0) [N/V]
  coupling_N_V: 0.0  # unused while modal_frequency_Hz = 0
  # clamped capacitance C_p of (5.41) per phase (with modal_frequency_Hz > 0) [F]
  capacitance_F: 0.0  # unused while modal_frequency_Hz = 0
  # radial slope dR/dr of the mode shape at the tooth radius (with modal_frequency_Hz > 0) [1/m]
  rim_slope_per_m: 0.0  # unused while modal_frequency_Hz = 0
teeth:  # Teeth on the top face of the substrate, tips shaped by the surface function (5.50).
  # number of evenly spaced teeth N (at least 3, the fewest a rotor rests on without tipping over) [1]
  count: 36  # assumed: the thesis gives no tooth count; 36 ≫ n + 1 keeps the perfect motor free of a drive line
  # tooth height above the substrate [m]
  height_m: 0.000635  # assumed: the rest of the 2.0 mm stator (13 mm / 6.5, chapter 8) over the substrate and PZT
  # angular span of a tooth over the tooth pitch [1]
  span_fraction: 0.7  # assumed (section 7.3.3 sweeps it)
  # inner radius of the teeth [m]
  inner_radius_m: 0.005  # assumed: teeth on the outer rim of the stator
  # outer radius of the teeth [m]
  outer_radius_m: 0.0065  # assumed: teeth reach the stator rim
  # rms of a random per-tooth height error (an imperfection; up to 5 µm, several wave amplitudes: beyond, the rotor rocks off the tallest teeth and tips over) [m]
  # plausible [0, 1e-07]: lapped tips are flat to ≈ 0.1–1 µm; the friction layer wears in to them, leaving a scatter below the contact's tens of nm of penetration
  height_error_rms_m: 0.0  # the perfect motor
  # random seed of the per-tooth height errors [1]
  height_error_seed: 0  # any: no errors by default
  # explicit height error of each tooth (overrides the random ones when not empty) [m]
  height_errors_m: []  # the perfect motor
rotor:  # Rigid rotor plus actuator arm, 6 DOF (section 5.6).
  # mass of the rotor with the actuator arm [kg]
  mass_kg: 0.003  # section 4.4: HDD actuator mass 3 g
  # moment of inertia about the spin axis (from 1e-10: a millimetre rotor's) [kg·m²]
  inertia_axial_kg_m2: 6e-07  # section 4.4: 600 g·mm²
  # moment of inertia about a diameter (tilt) (from 1e-10: a millimetre rotor's) [kg·m²]
  # plausible [2e-07, 4.5e-07]: a flat body has I_x + I_y = I_axial; the arm makes the two unequal (the model takes one): 1/3 to 3/4 of I_axial
  inertia_tilt_kg_m2: 3e-07  # assumed: flat axisymmetric rotor+arm, perpendicular-axis theorem I_tilt = I_axial/2
  # height of the centre of mass above the contact face [m]
  # plausible [0, 0.002]: a rotor disc about 1 mm thick with the arm on top: 0–2 mm above its face
  com_height_m: 0.0005  # assumed
  # slope of a conical contact face (0: flat) [rad]
  face_cone_angle_rad: 0.0  # assumed flat (a conical rotor face is in Table 4.1)
  # radius where a conical or curved face touches the undeformed tooth tips [m]
  face_reference_radius_m: 0.00575  # assumed: the middle of the teeth
  # quadratic profile term c of the face, z = c·(r − r_ref)² (any surface of revolution to second order; |c| up to 1000 1/m, the range both models are run over) [1/m]
  face_curvature_1_m: 0.0  # assumed flat
  # moment arm from the motor axis to the arm tip [m]
  arm_length_m: 0.02  # chapter 6: nominal 20 mm
spring:  # Preload spring: axial, radial and angular stiffness and damping (5.128–5.133).
  # spring whose stiffnesses apply: the new flat pull spring, the cylinder spring, or custom (the three stiffnesses given)
  preset: pull  # Table 4.5: the new flat pull spring
  # axial stiffness (−1: the preset's) [N/m]
  axial_stiffness_N_m: -1.0  # Table 4.5 via the preset
  # radial stiffness (−1: the preset's) [N/m]
  radial_stiffness_N_m: -1.0  # Table 4.5 via the preset
  # tilt stiffness (−1: the preset's) [N·m/rad]
  angular_stiffness_Nm_rad: -1.0  # Table 4.5 via the preset
  # damping ratio of each spring mode [1]
  # plausible [0.005, 0.1] (log): a steel flexure alone 0.1–1 %; its clamps, the arm's pivot and air add up to a few %
  damping_ratio: 0.02  # assumed: light structural damping
  # axial force pressing the rotor onto the teeth (up to the hundreds of newtons of a 60–100 mm motor) [N]
  preload_N: 1.0  # design brief: 1 N preload
support:  # The rotor's support beside the spring: bearings on the shaft, the arm's crash stops.
  # radial stiffness of the bearings on the rotor's axis, added to the spring's (0: no bearing) [N/m]
  bearing_radial_stiffness_N_m: 0.0  # assumed 0: the thesis's model holds the rotor by the spring alone; a preloaded miniature ball-bearing pair plausibly gives 1e6–2e7 N/m
  # tilt stiffness of the bearing pair, added to the spring's (0: no bearing) [N·m/rad]
  bearing_tilt_stiffness_Nm_rad: 0.0  # assumed 0 (no bearing); k_r·L²/2 of a pair L = 2–4 mm apart: plausibly 1–100 N·m/rad
  # damping ratio of each bearing mode (on the bearing's own stiffness) [1]
  bearing_damping_ratio: 0.02  # assumed: light structural damping, as the spring's; plausibly 0.005–0.1
  # rotation of the arm between its two crash stops, centred on the start angle (0: free rotation, a speed–torque bench) [rad]
  stroke_rad: 0.0  # 0: free; the servo runs use HDD_STROKE_RAD (trum_ros.servo.loop, assumed 0.8 rad)
  # angular stiffness of a crash stop once the arm presses into it [N·m/rad]
  stop_stiffness_Nm_rad: 10.0  # assumed: an elastomer bumper, 0.5 mrad (10 µm at the tip) under a few mN·m; plausibly 1–100 N·m/rad
  # damping ratio of the arm on a crash stop (on the axial inertia) [1]
  stop_damping_ratio: 0.3  # assumed: an elastomer bumper absorbs most of the impact; plausibly 0.1–1
contact:  # Stator–rotor contact through the rotor's viscoelastic friction layer (5.63, 5.101).
  # k_R: contact pressure per penetration (5.63; up to 1e17: at 1e18 the averaged model's step meets its 1 ns floor at the first contact) [N/m³]
  # plausible [5e+11, 2e+13] (log): E/t of polymer friction layers: E 0.1–2 GPa, t 0.1–0.2 mm
  stiffness_N_m3: 2000000000000.0  # assumed: E/t of a friction layer, E = 0.2 GPa, t = 0.1 mm
  # c_V: contact pressure per penetration rate (5.63; up to 1e8, a damping time c_V/k_R of 50 µs at the default k_R: stiffer damping makes the averaged model's step underflow) [Pa·s/m]
  # plausible [50000, 2e+06] (log): c_V = η·k_R/ω: polymer loss factors η 0.02–0.2 between the 25 kHz contact modes and the 120 kHz wave, at the default k_R
  damping_Pa_s_m: 200000.0  # assumed: a contact damping time c_V/k_R = 0.1 µs (≈ 1/80 wave period)
  # Coulomb friction coefficient μ [1]
  friction_coefficient: 0.3  # section 7.2: μ = 0.3
  # slip speed over which the Coulomb friction's sign is smoothed [m/s]
  slip_regularization_m_s: 0.002  # assumed: < 1 % of the crest speed; step-refinement tests show it converged
  # contact nodes across each tooth (radially; up to 64: with nodes_per_tooth the thesis's 40,000 nodes in all fit) [1]
  nodes_radial: 3  # assumed (thesis: 40,000 nodes in all)
  # contact nodes along each tooth (circumferentially), resolved model (up to 512) [1]
  nodes_per_tooth: 8  # assumed (thesis: 40,000 nodes in all)
drive:  # Two-phase drive v_A = V_A cos ωt, v_B = V_B cos(ωt + φ).
  # voltage amplitude V_A of phase A [V]
  amplitude_A_V: 50.0  # design brief: 100 V peak-to-peak per phase
  # voltage amplitude V_B of phase B [V]
  amplitude_B_V: 50.0  # design brief: 100 V peak-to-peak per phase
  # phase φ of B relative to A; its sign sets the direction [rad]
  phase_rad: 1.5707963267948966  # 90° apart: a pure travelling wave (3.5)
  # drive frequency of both phases (1 kHz–1 MHz: every TRUM's drive) [Hz]
  frequency_Hz: 121000.0  # assumed: just below the (0,4) resonance (121.4 kHz free, ≈122 kHz in contact), as the thesis drives at 119 kHz below its 122.5 kHz mode (Tables 4.3, 6.2)
load:  # External wrench on the rotor in the stator frame (a brake on a +z spin has torque_z < 0).
  # external torque about the spin axis (up to the several N·m of a 100 mm motor's stall torque) [N·m]
  torque_z_Nm: 0.0  # no load
  # constant external torque about x (tilting) [N·m]
  bias_torque_x_Nm: 0.0  # none (Table 6.1 cases 3 and 4 have one)
  # constant external torque about y (tilting) [N·m]
  bias_torque_y_Nm: 0.0  # none (Table 6.1 cases 3 and 4 have one)
  # external lateral force along x [N]
  force_x_N: 0.0  # no load
  # external lateral force along y [N]
  force_y_N: 0.0  # no load
imperfection:  # Assembly imperfections (chapter 6): each is zero for the perfect motor.
  # rotor tilt about x at t = 0 (up to 1 mrad: a rotor released more tilted slams onto the teeth, which neither model follows) [rad]
  initial_tilt_x_rad: 0.0  # the perfect motor (chapter 6's cases: 1e-5 rad)
  # rotor tilt about y at t = 0 (up to 1 mrad, as initial_tilt_x_rad) [rad]
  initial_tilt_y_rad: 0.0  # the perfect motor (chapter 6's cases: 1e-5 rad)
  # offset of the spring's anchor along x: the rotor axis off the stator axis (with the lateral loads' deflection at most half the lateral bound, which scales with the stator: 0.5 mm on a 6.5 mm stator) [m]
  # plausible [0, 5e-06]: shaft-to-bore fits of a precision assembly: a few µm
  radial_misalignment_m: 0.0  # the perfect motor
  # free play of the axial spring (the preload still acts) [m]
  # plausible [0, 2e-06]: free play of a preloaded spring's seat: 0–2 µm
  axial_clearance_m: 0.0  # the perfect motor
solver:  # Numerics of the resolved integrator.
  # RK4 steps per drive period [1]
  steps_per_period: 36  # assumed: step-refinement tests show < 1 % change at 2×
  # integration steps per output sample [1]
  output_decimation: 4  # assumed: 36/4 = 9 samples per period (1.09 MHz)
  # rotor spin at t = 0 [rad/s]
  initial_spin_rad_s: 0.0  # at rest
  # a spin the rotor is held at (speed–torque points); NaN: the rotor is free [rad/s]
  prescribed_spin_rad_s: .nan  # a free rotor
  # share of a run, at its end, that steady-state means use [1]
  steady_window_fraction: 0.5  # assumed: the second half
averaged:  # Numerics of the averaged (real-time) integrator.
  # largest step of the step-size control while the rotor moves laterally, axially or in tilt [s]
  time_step_s: 0.0001  # measured: see docs/numerics.md
  # largest step while the rotor's lateral offset and tilt are still [s]
  quiet_time_step_s: 0.001  # measured: see docs/numerics.md
  # steps per period of the rotor's fastest lateral or tilt mode (on its spring and the contact layer) while the rotor moves laterally or in tilt: a step that does not resolve a lightly damped mode damps it, and would suppress a growing tilt [1]
  rotor_steps_per_period: 16  # measured: see docs/numerics.md
  # local error per step (of the embedded first-order solution) as a fraction of each state's natural scale (from 1e-5: tighter, the step meets its 1 ns floor on the contact's stiff modes) [1]
  tolerance: 0.01  # measured: see docs/numerics.md
  # circumferential contact nodes per tooth of the period averages (radially: contact.nodes_radial; up to 64: 1 and 8 agree to 1e-5) [1]
  nodes_per_tooth: 1  # measured: see docs/numerics.md
  # Gauss points on each panel of a contact arc (the arc cut at the stick points and where the pressure ends); 0: chosen by the model from an error estimate at the running motor [1]
  arc_points: 0  # 0: chosen by the model (see docs/numerics.md)
  # output samples per second [Hz]
  output_rate_Hz: 500000.0  # assumed: > 2× the drive frequency keeps the rebuilt drive line
