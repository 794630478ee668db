"""trum_ros: a virtual travelling-wave ultrasonic motor (TRUM) HDD actuator for ROS 2."""

__version__ = "0.1.0"
