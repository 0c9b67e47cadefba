"""ROS-free core of ros_sphere_robot (numpy, scipy, numba, mcap only; never rclpy or *_msgs)."""
