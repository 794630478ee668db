# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# Thesis Table 6.1, case 4: cylinder spring, initial tilt 1e-5 rad about y plus a constant
# bias torque of 2e-4 N m about y (magnitude assumed, as in case 3).
name: thesis_case4
spring:
  preset: cylinder  # Table 6.1 case 4: the cylinder spring (Table 4.5)
load:
  bias_torque_y_Nm: 2.0e-4  # Table 6.1 case 4: a bias torque; magnitude assumed as in case 3
imperfection:
  initial_tilt_y_rad: 1.0e-5  # Table 6.1 case 4: initial tilt 1e-5 rad
