# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# Thesis Table 6.1, case 3: pull spring, initial tilt 1e-5 rad about y plus a constant bias
# torque about y. The thesis gives no bias magnitude: 2e-4 N m is assumed (about 12 % of
# this motor's stall torque).
name: thesis_case3
load:
  bias_torque_y_Nm: 2.0e-4  # Table 6.1 case 3: a bias torque; magnitude assumed (about 12 % of the stall torque)
imperfection:
  initial_tilt_y_rad: 1.0e-5  # Table 6.1 case 3: initial tilt 1e-5 rad
