"""Typed schemas, with their defaults, of `conf/controller/*.yaml` and the `eval:` block of `leaper eval`."""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import II

from leaper.errors import ConfigError

CONTROLLERS = ("policy", "open_loop", "ilqr")


@dataclass
class ControllerConfig:
    """One controller kind and every kind's settings (each option of conf/controller/ sets `name` only)."""

    name: str = "policy"  # policy (a leaper train run) | open_loop (the paper's Open-Loop) | ilqr (iLQR tracking)
    # open_loop: velocity command = plan velocity + tracking_gain * (planned hand pose - hand pose) / dt
    tracking_gain: float = 0.5
    # iLQR (used when name == "ilqr")
    iterations: int = 30
    tol: float = 1e-4
    max_seconds: float = 60.0  # wall-clock limit of the solve on the plan (reason "time_limit" when hit)
    regularization: str = "control"  # Levenberg-Marquardt mu on Q_uu (control) or on V_xx (state)
    # The plan solve's transcription: single = iLQR from the rollout of the plan's controls (the paper's baseline);
    # multiple = FDDP (multiple shooting, leaper/control/ilqr.py:fddp) from the plan's states as nodes, gaps closed by the solve.
    shooting: str = "single"
    # Central differences of the whole 0.1 s step with pose-only coordinates: 2 mm gave the lightest-tailed
    # one-step prediction error and Jacobian spectral radius <= 2.7 on Env 1's plan (full state, 5 mm: 7.1; 1 mm: 55).
    fd_eps: float = 2e-3
    coords: str = "pose"  # pose: (x, y, yaw) of the 4 bodies (12) | full: poses and their rates (24)
    # MuJoCo timestep of the derivative model (the true step keeps the scene's 2 ms): a smoothed model.
    # On Env 1's plan 10 ms predicted contact steps no worse than 2 ms (median error 1.2 vs 3.6) at 1/3 the cost.
    fd_timestep: float = 0.01
    linearization: str = "step"  # step: central differences of the 0.1 s step | chain: substep mjd_transitionFD chained
    # Receding horizon: every `replan_every` steps (0 = never: the plan solve's time-varying gains only)
    # re-solve the next `window` steps from each episode's current MuJoCo state, on the nominal model,
    # warm-started from the previous solution, tracking the plan solve's optimum; `window_iterations` per solve.
    replan_every: int = 0
    window: int = 15
    window_iterations: int = 3
    # What the windows track: solve = the plan solve's optimum (X*, U*), warm-started from it; plan = the plan itself
    # (its states and controls, as the plan solve's cost does). Where the plan solve stalls far from the plan (Env 3:
    # 1.56 M -> 1.41 M), X* is a trajectory that fails, and windows tracking it converge around it at once.
    window_reference: str = "solve"
    # Weights (see tracking_cost). The quasistatic plan's hand path is only a means: replayed in MuJoCo
    # it leaves the target 13.5 cm from the goal even in nominal physics, so tracking it tightly (or
    # the cubes' planned poses) pins iLQR to a failing trajectory; the target's path and the goal matter.
    w_hand: float = 0.1  # cost of 1 cm of hand error to the plan
    w_target: float = 10.0  # cost of 1 cm of target error to the plan
    w_cubes: float = 0.0  # cost of 1 cm of error of the other two cubes to the plan
    w_yaw: float = 0.1  # weight of 0.1 rad of a body's yaw error relative to 1 cm of its position error
    w_velocity: float = 0.01  # cost of 0.1 m/s (rad/s) of any joint velocity
    w_control: float = 1.0  # cost of a control at its limit, deviating from the plan's control
    w_terminal: float = 1000.0  # extra cost of 1 cm of final target error to `terminal`
    terminal: str = "goal"  # goal: the final target position is weighed against the goal centre | plan: the plan's last state

    def validate(self) -> "ControllerConfig":
        if self.name not in CONTROLLERS:
            raise ConfigError(f"controller={self.name!r}: must be one of {', '.join(CONTROLLERS)}")
        if self.iterations < 1:
            raise ConfigError(f"controller.iterations={self.iterations}: must be >= 1")
        if not self.tol > 0:
            raise ConfigError(f"controller.tol={self.tol}: must be > 0")
        if self.terminal not in ("goal", "plan"):
            raise ConfigError(f"controller.terminal={self.terminal!r}: must be goal or plan")
        if self.coords not in ("pose", "full"):
            raise ConfigError(f"controller.coords={self.coords!r}: must be pose or full")
        if self.shooting not in ("single", "multiple"):
            raise ConfigError(f"controller.shooting={self.shooting!r}: must be single (iLQR) or multiple (FDDP from the plan's states)")
        if self.regularization not in ("control", "state"):
            raise ConfigError(f"controller.regularization={self.regularization!r}: must be control or state")
        if not 0 < self.fd_timestep <= 0.02:
            raise ConfigError(f"controller.fd_timestep={self.fd_timestep}: must be in (0, 0.02] s")
        if not self.max_seconds > 0:
            raise ConfigError(f"controller.max_seconds={self.max_seconds}: must be > 0")
        if self.replan_every < 0 or self.window < 1 or self.window_iterations < 1:
            raise ConfigError(f"controller.replan_every={self.replan_every}, window={self.window}, window_iterations="
                              f"{self.window_iterations}: need replan_every >= 0 (0 = off), window >= 1, window_iterations >= 1")
        if self.window_reference not in ("solve", "plan"):
            raise ConfigError(f"controller.window_reference={self.window_reference!r}: must be solve (the plan solve's optimum) or plan")
        if self.linearization not in ("step", "chain"):
            raise ConfigError(f"controller.linearization={self.linearization!r}: must be step or chain")
        if not 0 < self.fd_eps < 1e-2:
            raise ConfigError(f"controller.fd_eps={self.fd_eps}: must be in (0, 1e-2)")
        if not 0 <= self.tracking_gain <= 1:
            raise ConfigError(f"controller.tracking_gain={self.tracking_gain}: must be in [0, 1] (1 = dead-beat)")
        for key in ("w_hand", "w_target", "w_cubes", "w_yaw", "w_velocity", "w_terminal"):
            if getattr(self, key) < 0:
                raise ConfigError(f"controller.{key}={getattr(self, key)}: must be >= 0")
        if not self.w_control > 0:
            raise ConfigError(f"controller.w_control={self.w_control}: must be > 0 (iLQR needs a positive control cost)")
        return self


@dataclass
class EvalConfig:
    episodes: int = 100  # evaluation episodes
    # Run episodes first_episode .. first_episode + episodes - 1 of the seed's sequence: a shard. Shards that tile
    # 0..n-1 (`-m eval.first_episode=0,50 eval.episodes=50`) are exactly one n-episode run, and `leaper report` pools them.
    first_episode: int = 0
    # Environments stepped as a batch. 20, as train.eval_num_envs: a policy's actions are a batched float32
    # forward pass whose last bits depend on the batch size, and pushing amplifies them (2 of 100 Env 2
    # episodes flipped at 8), so `leaper eval` of a train run repeats its final eval.json only at the same size.
    num_envs: int = 20
    # Randomised physics and observation noise follow the scene's env.randomisation.enabled and env.obs_noise.enabled
    # (one knob each); eval.randomise / eval.obs_noise=true|false override them for this evaluation (leaper eval says so).
    randomise: bool = II("env.randomisation.enabled")
    obs_noise: bool = II("env.obs_noise.enabled")
    action_delay: int = 0  # apply each action this many control steps late (robustness beyond the paper)
    record_episodes: int = 100  # at most this many episodes go into eval.rrd and rollouts.mcap
    # S: episodes start from the task's start distribution (the paper's test). plan: episode i starts at rest in plan
    # state i mod n (the train run's plan.npz or plan=), and eval.json gets by_start_index; controller=policy or
    # open_loop (which then executes the plan's rest from that state).
    start: str = "S"

    def validate(self) -> "EvalConfig":
        if self.episodes < 1:
            raise ConfigError(f"eval.episodes={self.episodes}: must be a positive integer")
        if self.first_episode < 0:
            raise ConfigError(f"eval.first_episode={self.first_episode}: must be >= 0 (the first episode id of this shard)")
        if self.num_envs < 1:
            raise ConfigError(f"eval.num_envs={self.num_envs}: must be a positive integer")
        if self.action_delay < 0:
            raise ConfigError(f"eval.action_delay={self.action_delay}: must be >= 0 control steps")
        if self.start not in ("S", "plan"):
            raise ConfigError(f"eval.start={self.start}: unknown; choose S (the task's start distribution) or plan (the plan's states)")
        if self.record_episodes < 0:
            raise ConfigError(f"eval.record_episodes={self.record_episodes}: must be >= 0")
        return self
