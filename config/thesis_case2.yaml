# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# Thesis Table 6.1, case 2: cylinder spring, initial tilt 1e-5 rad about y.
name: thesis_case2
spring:
  preset: cylinder  # Table 6.1 case 2: the cylinder spring (Table 4.5)
imperfection:
  initial_tilt_y_rad: 1.0e-5  # Table 6.1 case 2: initial tilt 1e-5 rad
