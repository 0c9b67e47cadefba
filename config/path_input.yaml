# path_input: goal paths / goal poses -> contact path. Keys match any namespace (/**), so one
# file serves every robot. Floats must be written with a decimal point (a declared float
# parameter refuses an integer). Every parameter, its unit and range:
# docs/interfaces_paths_generator.md.
/**/path_input:
  ros__parameters:
    frame_id: odom
    odom_timeout_s: 0.5
    diagnostics_rate_hz: 1.0
    pose_solve_budget_s: 2.0       # compute time of one goal pose (docs/operation.md, Preemption)
    mode: polyline                 # = trajectory_generator's mode (test/test_config.py)
    limits:
      max_poses: 5000
      max_coordinate_m: 1000.0
      min_segment_m: 0.0001
      simplify_tolerance_m: 0.01
      start_tolerance_m: 0.01
    pose_goal:
      n_segments: 4
      max_starts: 64
      n_solutions: 4
      tolerance: 1.0e-10
      max_length_m: 100.0
      min_segment_m: 1.0e-09
      seed: 0
      max_evaluations: 10000       # work budget of one goal pose (deterministic)
      orientation_tolerance_rad: 0.03    # closed-loop pose goals (docs/operation.md, Pose goals);
                                   # ours (default 0.035, 2 deg): a margin under 2 deg for
                                   # the creep after the check
      max_corrections: 3
    plan:                          # = trajectory_generator's limits.* (test/test_config.py)
      max_swing_rad: 0.2
      max_swing_rate_rad_s: 2.0
      max_torque_nm: 0.0
      max_speed_mps: 0.0
      min_duration_s: 0.2
      max_duration_s: 4.0          # bounds preemption, as the generator's
      fixed_duration_s: 0.0
      max_swings: 32
      duration_resolution_s: 0.001
    reference:                     # = trajectory_generator's reference.* (test_config.py)
      max_gimbal_rate_rad_s: 24.0
    robot:
      shell_radius: 0.1
