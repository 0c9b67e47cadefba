"""rclpy nodes, one module per executable (``<name>_node.py`` -> ``ros2 run ... <name>``)."""
