"""ROS-free physics core: parameters, stator, teeth, rotor, spring, contact, integrators.

Nothing here imports rclpy.
"""
