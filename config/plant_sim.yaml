# Overrides for the plant_sim node (defaults, units and ranges live in the parameter
# dataclasses: PlantSimParams, SphereParams 'robot.*', InitialState 'initial.*',
# Perturbations 'perturbation.*', ActuatorParams 'actuator.*', DriveStopParams 'drive_stop.*';
# `ros2 param describe` shows them). Every parameter is listed in docs/interfaces_plant_controller.md. Floats are written
# as floats (an integer for a float parameter is an error at declaration). '/**/plant_sim'
# matches any robot namespace.
/**/plant_sim:
  ros__parameters:
    publish_rate_hz: 200.0        # odom + joint_states tick [Hz]
    integration_step_s: 0.001     # RK4 step: 1 kHz of simulated time [s]
    markers_rate_hz: 10.0         # [Hz], 0.0 disables the markers (display only: 0.7 ms each)
    diagnostics_rate_hz: 1.0      # [Hz]
    command_timeout_s: 0.1        # effort_cmd older than this: controller lost [s]
    frame_id: 'odom'
    child_frame_id: 'base_link'
    publish_clock: false          # true: the plant drives /clock (others use_sim_time)
    real_time_factor: 1.0         # simulated s per wall s with publish_clock
    lockstep: false               # with publish_clock: each step waits for an effort_cmd
    realtime_priority: 50         # SCHED_FIFO on the wall clock when allowed (0: off)
    robot.shell_radius: 0.1       # [m]
    robot.shell_mass: 1.0         # [kg]
    robot.pendulum_mass: 1.5      # [kg]
    robot.pendulum_com: 0.04      # [m]
    initial.position: [0.0, 0.0]  # [m]
    perturbation.rolling_resistance: 0.0   # [N m s/rad]
    perturbation.slope: 0.0                # [rad]
    perturbation.noise.position: 0.0       # std [m]
    actuator.enabled: true                 # gimbal motor limits (false: ideal motors)
    actuator.stall_torque: 2.0             # [N m] peak torque at rest, largest braking torque
    actuator.no_load_speed: 50.0           # [rad/s] end of the torque-speed line
    actuator.rate_limit: 30.0              # [rad/s] governor: brakes beyond this gimbal rate
    drive_stop.enabled: true               # controller lost: brake to rest, hold (false: coast)
    drive_stop.hold_at_rest: true          # at rest after the stop: hold (false: torque off)
    drive_stop.brake.max_deceleration_mps2: 1.0   # the controller's brake.* defaults
