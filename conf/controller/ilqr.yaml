# iLQR around the planned trajectory, initialised with the plan's controls, applied with its
# time-varying feedback gains u_t = U_t + K_t (x_t - X_t), computed on the nominal MuJoCo model;
# with replan_every > 0 re-solved on a receding horizon from each episode's current state.
# Every key, its default and comment: ControllerConfig in leaper/control/config.py.
defaults:
  - base_controller        # the typed controller config
  - _self_
name: ilqr
