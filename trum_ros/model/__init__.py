"""ROS-free physics core: parameters, stator, teeth, rotor, spring, contact, integrators.

Nothing here imports rclpy. The two integrators are the subpackages ``resolved`` and
``averaged``; ``rotor_dynamics`` and ``contact_layer`` hold the physics both share.
numba's cache (``cache=True`` on the entry points) checks only the file that defines each
entry point, not the modules of the helpers compiled into it: after editing a helper
module, delete the ``__pycache__`` folders under ``trum_ros/model``.
"""
