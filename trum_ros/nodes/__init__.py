"""ROS 2 nodes: ``sim``, ``record`` and ``replay`` (the only modules that import rclpy)."""
