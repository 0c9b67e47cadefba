# Overrides for the fat_controller node (defaults, units and ranges live in the parameter
# dataclasses: FatControllerParams, and ControllerParams under 'controller.*' with the
# controller's own model 'controller.model.*'; `ros2 param describe` shows them). Every
# parameter is listed in docs/interfaces_plant_controller.md. Floats are written as floats.
# '/**/fat_controller' matches any robot namespace.
/**/fat_controller:
  ros__parameters:
    rate_hz: 200.0                    # rate of the timer mode (trigger_on_state false) [Hz]
    state_timeout_s: 0.05             # no odom/joint_states this long -> zero torque [s]
    trigger_on_state: true            # compute on every joint_states (false: on a timer)
    diagnostics_rate_hz: 1.0          # [Hz]
    realtime_priority: 50             # SCHED_FIFO on the wall clock when allowed (0: off)
    # Gains, FAT settings and the torque limit (controller.position_gain, ...,
    # controller.torque_limit, controller.fat_gain) keep the defaults of
    # core/controller.py ControllerParams unless overridden here.
    # The controller's own model: the same robot as plant_sim's robot.* (change one without
    # the other to study model mismatch).
    controller.model.shell_radius: 0.1    # the controller's model [m]
    controller.model.shell_mass: 1.0      # [kg]
    controller.model.pendulum_mass: 1.5   # [kg]
    controller.model.pendulum_com: 0.04   # [m]
