"""
ros_sphere_robot: planning, control and simulation for a pendulum-driven spherical robot.

Subpackages
-----------
core
    The ROS-free science: dynamics, planning, control, simulation, recording helpers.
adapters
    Pure conversions between ROS messages and core value objects.
nodes
    Thin rclpy nodes, one module per executable.
tools
    Command-line tools (main job runner, offline runs, reports, tables).
"""

__version__ = '0.1.0'
