# trajectory_generator: contact paths -> 3-D references. Keys match any namespace (/**).
# Floats must be written with a decimal point. Every parameter, its unit and range:
# docs/interfaces_paths_generator.md. robot.* must describe the same robot as the controller's
# model (the plant may differ: model mismatch).
/**/trajectory_generator:
  ros__parameters:
    frame_id: odom
    sample_rate_hz: 200.0
    path_rate_hz: 20.0
    diagnostics_rate_hz: 2.0
    start_delay_s: 0.5
    replan_margin_s: 0.3
    state_timeout_s: 0.5
    max_points: 200000
    rest_speed_mps: 0.01
    planning_budget_s: 1.0   # compute time of one plan (docs/operation.md, Preemption)
    mode: polyline           # or continuous: no stops, a smoothed curve through every pose
                             # (docs/paths.md, Continuous mode); = path_input's mode
    continuous:              # the continuous mode's own limits (defaults; lean, torque and
      max_speed_mps: 0.5     # gimbal limits are limits.* and reference.*)
      max_accel_mps2: 0.25
      max_lateral_accel_mps2: 0.25
      min_turn_radius_m: 0.2
      tolerance_m: 0.01
    limits:
      # ours (defaults 1.2 rad, no rate limit): gentle swings. The shell's attitude is the
      # holonomy of the rolled path, so it integrates every millimetre of tracking deviation:
      # in the in-process loop (= the lockstep stack) 8 random goal poses ended 1.9-17.7 deg
      # off at 0.6 rad / 8 rad/s, 0.4-4.1 deg at 0.3 / 3, 0.1-2.0 deg at 0.2 / 2 (mean plan
      # 4.3, 5.9, 7.2 s), with the controller's law computed for the start of its hold. With
      # the hold-midpoint law (default since) 10 goal poses end 0.006-0.03 deg off at 0.2 / 2
      # (docs/control.md, The zero-order hold). A short move is otherwise a fast swing
      # (16.5 rad/s for 1 cm at 0.6 rad) that the controller's supervisor stops at 12 rad/s.
      max_swing_rad: 0.2
      max_swing_rate_rad_s: 2.0
      max_torque_nm: 0.0
      max_speed_mps: 0.0
      min_duration_s: 0.2
      max_duration_s: 4.0    # ours: every swing ends at rest within 4 s, so a new goal
                             # takes over within replan_margin_s + 4 s (default 0: none)
      fixed_duration_s: 0.0
      max_swings: 32
      duration_resolution_s: 0.001
    reference:
      # ours (default 0: no check): a plan must not need more gimbal rate than the motors
      # give; near the singularity the rate grows as 1 / |cos q2| (31-34 rad/s at
      # |cos q2| = 0.10-0.11 on the gentle swings here) and the plant's governor brakes at
      # actuator.rate_limit = 30 rad/s: such a segment is tacked (docs/operation.md)
      max_gimbal_rate_rad_s: 24.0
    robot:
      shell_mass: 1.0
      shell_radius: 0.1
      pendulum_mass: 1.5
      pendulum_com: 0.04
      pendulum_inertia_transverse: 0.0008
      pendulum_inertia_axial: 0.0
      gravity: 9.81
