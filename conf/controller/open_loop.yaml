# The paper's "Open-Loop": the plan run in MuJoCo by a velocity controller that tracks the plan's
# hand states, u = u_plan + tracking_gain * (hand_plan - hand) / dt. Give plan=<plan.npz>.
# Every key, its default and comment: ControllerConfig in leaper/control/config.py.
defaults:
  - base_controller        # the typed controller config
  - _self_
name: open_loop
