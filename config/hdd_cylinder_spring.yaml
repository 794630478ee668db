# trum_ros parameter file: an overlay on the defaults (config/hdd_pull_spring.yaml, what each
# parameter means and where its default comes from). It lists only the keys that differ from
# them, each with why; every other key takes its default. Load with `trum simulate --config FILE`.
#
# The thesis's HDD actuator with the cylinder spring (Table 4.5), perfect assembly,
# 100 V peak-to-peak per phase, 90° apart, no load.
name: hdd_cylinder_spring
spring:
  preset: cylinder  # Table 4.5: the cylinder spring in place of the new flat pull spring
