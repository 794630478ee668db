# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# A second motor: a 60 mm-class industrial TRUM of the Shinsei USR60 kind (n = 9, ~40 kHz,
# 90 teeth on the outer 2 mm of the stator, a disc-spring preload of 170 N, a polymer
# friction lining), its stator mode given as modal data rather than computed. Where a value
# is marked "assumed" it is a plausible value for this class of motor, not a datasheet's;
# it runs with the default numerics of both integrators.
name: usr60_class
stator:
  inner_radius_m: 0.010  # assumed: a 20 mm hub clamp
  outer_radius_m: 0.031  # 60 mm class: the teeth band ends at 31 mm (a 62 mm stator)
  substrate_thickness_m: 0.0025  # assumed: a 2.5 mm steel ring (sets the neutral plane, hence the tip lever)
  piezo_thickness_m: 0.0005  # assumed: a 0.5 mm PZT ring
  nodal_diameters: 9  # the USR60's 9-wave travelling mode
  quality_factor: 200.0  # assumed: a steel stator's Q under a polymer lining
  modal_frequency_Hz: 38500.0  # assumed: the free (0,9) mode 1.5 kHz below the 40 kHz drive (driven above resonance)
  modal_mass_kg: 0.02  # assumed: ~1/3 of the ~60 g ring with teeth, for a mode normalised to the rim amplitude
  coupling_N_V: 0.8  # assumed: gives a ~1.5 µm free wave at 175 V and 40 kHz
  capacitance_F: 5.0e-9  # assumed: ~5 nF per phase, the order of a 60 mm PZT ring's
  rim_slope_per_m: 60.0  # assumed: the mode shape rises towards the rim by ~6 % per mm
teeth:
  count: 90  # 90 teeth on the 29-31 mm band
  height_m: 0.002  # assumed: 2 mm teeth
  inner_radius_m: 0.029  # the 29-31 mm teeth band
  outer_radius_m: 0.031  # the 29-31 mm teeth band
rotor:
  mass_kg: 0.12  # assumed: rotor, shaft and output flange
  inertia_axial_kg_m2: 2.0e-5  # assumed: ½·m·r² of a 40 g, 32 mm disc plus the shaft
  inertia_tilt_kg_m2: 1.0e-5  # assumed: flat rotor, I_tilt = I_axial/2
  com_height_m: 0.005  # assumed: 5 mm above the contact face
  face_reference_radius_m: 0.030  # the middle of the teeth band
  arm_length_m: 0.03  # no arm: the reported "arm tip" is a point on the rotor's rim
spring:
  preset: custom  # a disc spring with the rotor on ball bearings, not an HDD spring
  axial_stiffness_N_m: 1.0e5  # assumed: a disc spring giving 170 N at 1.7 mm
  radial_stiffness_N_m: 1.0e7  # assumed: the shaft's ball bearings
  angular_stiffness_Nm_rad: 1000.0  # assumed: a bearing pair ~10 mm apart
  preload_N: 170.0  # 170 N preload (the issue's USR60-class motor)
contact:
  stiffness_N_m3: 7.0e11  # assumed: a polymer lining that sinks ~1 µm under 170 N, the order of the wave
  damping_Pa_s_m: 7.0e4  # assumed: the default motor's contact damping time c_V/k_R = 0.1 µs
  friction_coefficient: 0.2  # μ = 0.2 (the issue's motor)
drive:
  amplitude_A_V: 175.0  # 175 V amplitude per phase (the issue's motor)
  amplitude_B_V: 175.0  # 175 V amplitude per phase (the issue's motor)
  frequency_Hz: 40000.0  # the USR60's 40 kHz drive
