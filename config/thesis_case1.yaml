# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# Thesis Table 6.1, case 1: pull spring, initial tilt 1e-5 rad (about y, the axis the
# thesis perturbs: Tables 6.2-6.5 show the largest tilt response in theta_y).
name: thesis_case1
imperfection:
  initial_tilt_y_rad: 1.0e-5  # Table 6.1 case 1: initial tilt 1e-5 rad
