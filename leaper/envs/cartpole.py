"""CartPole, the paper's motivating example: move the cart to x_G and arrive with the pole up.

Dynamics are analytic (numpy, batched), not MuJoCo: the classic frictionless cart-pole of
Barto, Sutton & Anderson (1983) in the corrected form of Florian (2007), integrated by RK4.
Being one smooth closed-form function, it is exactly the f(x, u) that iLQR linearises (its
finite differences are accurate to ~1e-9 here), thousands of envs step in one numpy call, and
every number in the study is reproducible bit for bit on CPU.

C-state s = (x, x_dot, theta, theta_dot): cart position (m) and velocity, pole angle from upright
(rad, positive clockwise as in Gym) and its rate. Action: the horizontal force on the cart (N),
clipped to +-force_max, held for one control step. Goal-conditioned view (the same as the
rearrangement envs, so the same DDPG+HER trains on it):
- observation (5-d): x, x_dot, sin theta, cos theta, theta_dot (angles as sin/cos: no 2 pi jump);
- achieved goal (2-d): (x, theta wrapped to [-pi, pi)); desired goal: (x_G, 0) = "cart at x_G, pole up";
- reward 0 when |x - g_x| <= goal_tolerance_x and |theta| <= goal_tolerance_theta, else -1: the
  goal is the cart position (the paper: "the agent must reach the goal x_G") reached with the pole
  up; the goal's angle coordinate (0 in the desired goal) is not compared, so a goal HER relabels
  with a falling pole's angle still asks for the pole up: no relabelled goal rewards toppling it;
- failure, as in the classic CartPole (Barto et al. 1983; Gym): the cart leaving the track
  (x outside [bounds_low[0], bounds_high[0]]) or the pole falling (theta outside
  [bounds_low[2], bounds_high[2]]). The horizon is fixed, so a failure does not end the episode:
  the state freezes where it left the bounds (absorbing) and every remaining step scores -1. A
  frozen state lies outside the bounds, so it is never in the goal box and the observation tells
  it apart (the MDP stays Markov), and HER's relabelled rewards remain a function of
  (achieved goal, goal) alone;
- success: inside the goal region at the episode's last step (hence never having failed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from leaper.envs.base import Step
from leaper.errors import ConfigError, InvalidStateError

STATE_NAMES = ("x", "x_dot", "theta", "theta_dot")


@dataclass
class CartPoleConfig:
    """CartPole of the paper's motivating example (`leaper ablate` only): move the cart from rest at x = 0 to x_G
    without the pole falling (CartPole's failure rule; see the module doc for the goal and reward).

    Analytic frictionless cart-pole dynamics (Barto et al. 1983 / Florian 2007, Gym's masses, a longer
    pole), RK4, batched in numpy. State (x, x_dot, theta, theta_dot): metres, m/s, radians from
    upright, rad/s. `base_cartpole` in Hydra's ConfigStore; conf/env/cartpole.yaml extends it.
    """

    name: str = "cartpole"  # env name; leaper train/eval/plan refuse it (they need a rearrangement scene)
    cart_mass: float = 1.0  # kg
    pole_mass: float = 0.1  # kg
    pole_half_length: float = 1.0  # m, pivot to the pole's centre of mass (a 2 m pole: slower to fall than Gym's 1 m)
    gravity: float = 9.81  # m/s^2
    force_max: float = 10.0  # N; the action is a horizontal force on the cart in [-force_max, force_max]
    control_dt: float = 0.1  # s per control step (10 Hz, as the rearrangement envs)
    substeps: int = 4  # RK4 substeps per control step (25 ms each)
    horizon: int = 30  # control steps per episode (3 s), fixed: a failure freezes the state, it does not end the episode
    goal_x: float = 0.5  # x_G, m: the cart position to reach
    goal_tolerance_x: float = 0.1  # m: |x - x_G| within this counts as at the goal
    goal_tolerance_theta: float = 0.2  # rad: |theta| within this counts as pole up; every goal, relabelled ones too, needs it
    # S: x_I = (0, 0, 0, 0) plus uniform noise of this half-width per state coordinate.
    start_noise: list[float] = field(default_factory=lambda: [0.05, 0.05, 0.05, 0.05])
    # State bounds [low, high] per coordinate (x, x_dot, theta, theta_dot): the support of U. Leaving the x or theta
    # bounds is failure: the state freezes there and every remaining step scores -1.
    bounds_low: list[float] = field(default_factory=lambda: [-2.0, -2.0, -0.6, -2.0])
    bounds_high: list[float] = field(default_factory=lambda: [2.0, 2.0, 0.6, 2.0])

    def validate(self) -> "CartPoleConfig":
        if self.name != "cartpole":
            raise ConfigError(f"env.name={self.name!r}: the CartPole config must be named 'cartpole'")
        for key in ("cart_mass", "pole_mass", "pole_half_length", "gravity", "force_max", "control_dt",
                    "goal_tolerance_x", "goal_tolerance_theta"):
            if not getattr(self, key) > 0:
                raise ConfigError(f"env.{key}={getattr(self, key)}: must be > 0")
        if self.substeps < 1 or self.horizon < 1:
            raise ConfigError(f"env.substeps={self.substeps}, env.horizon={self.horizon}: must be positive integers")
        for key in ("start_noise", "bounds_low", "bounds_high"):
            if len(getattr(self, key)) != 4:
                raise ConfigError(f"env.{key}: expected 4 values (x, x_dot, theta, theta_dot), got {getattr(self, key)}")
        if min(self.start_noise) < 0:
            raise ConfigError(f"env.start_noise={self.start_noise}: half-widths must be >= 0")
        if any(lo >= hi for lo, hi in zip(self.bounds_low, self.bounds_high)):
            raise ConfigError(f"env.bounds_low={self.bounds_low} must be below env.bounds_high={self.bounds_high}")
        if not self.bounds_low[0] <= self.goal_x <= self.bounds_high[0]:
            raise ConfigError(f"env.goal_x={self.goal_x}: must lie inside the cart bounds [{self.bounds_low[0]}, {self.bounds_high[0]}]")
        lo, hi = self.bounds_low, self.bounds_high
        if not (lo[0] < self.goal_x - self.goal_tolerance_x and self.goal_x + self.goal_tolerance_x < hi[0]
                and lo[2] < -self.goal_tolerance_theta and self.goal_tolerance_theta < hi[2]):
            raise ConfigError(f"env.goal_x={self.goal_x} +- goal_tolerance_x={self.goal_tolerance_x}, +- goal_tolerance_theta="
                              f"{self.goal_tolerance_theta}: the goal region must lie inside the x and theta bounds (outside them is failure)")
        return self


def wrap_angle(theta: np.ndarray) -> np.ndarray:
    """Angles mapped to [-pi, pi)."""
    return (np.asarray(theta) + np.pi) % (2 * np.pi) - np.pi


class CartPoleDynamics:
    """The discrete-time map s_{t+1} = f(s_t, u_t) of one control step, batched over leading axes."""

    def __init__(self, cfg: CartPoleConfig):
        self.mc, self.mp, self.l, self.g = cfg.cart_mass, cfg.pole_mass, cfg.pole_half_length, cfg.gravity
        self.force_max = cfg.force_max
        self.dt = cfg.control_dt
        self.substeps = cfg.substeps

    def derivative(self, s: np.ndarray, force: np.ndarray) -> np.ndarray:
        """ds/dt of the frictionless cart-pole (Florian 2007, eq. 23-24 with zero friction)."""
        x_dot, th, th_dot = s[..., 1], s[..., 2], s[..., 3]
        sin, cos = np.sin(th), np.cos(th)
        total = self.mc + self.mp
        tmp = (force + self.mp * self.l * th_dot**2 * sin) / total
        th_acc = (self.g * sin - cos * tmp) / (self.l * (4.0 / 3.0 - self.mp * cos**2 / total))
        x_acc = tmp - self.mp * self.l * th_acc * cos / total
        return np.stack([x_dot, x_acc, th_dot, th_acc], axis=-1)

    def __call__(self, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        force = np.clip(np.asarray(u, dtype=np.float64)[..., 0], -self.force_max, self.force_max)
        return self.integrate(np.asarray(s, dtype=np.float64), force)

    def integrate(self, s: np.ndarray, force: np.ndarray) -> np.ndarray:
        """One control step under a force already within its limits; any dtype (complex steps linearise it)."""
        h = self.dt / self.substeps
        for _ in range(self.substeps):  # RK4: Euler at 20 Hz visibly gains energy on a swinging pole
            k1 = self.derivative(s, force)
            k2 = self.derivative(s + 0.5 * h * k1, force)
            k3 = self.derivative(s + 0.5 * h * k2, force)
            k4 = self.derivative(s + h * k3, force)
            s = s + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        return s


class CartPoleEnv:
    """Batched goal-conditioned CartPole (implements `leaper.envs.base.GoalEnv`)."""

    obs_dim = 5
    goal_dim = 2
    action_dim = 1
    state_shape = (4,)

    def __init__(self, cfg: CartPoleConfig, num_envs: int = 1, seed: int = 0):
        self.cfg = cfg.validate()
        self.num_envs = int(num_envs)
        self.horizon = cfg.horizon
        self.action_high = np.array([cfg.force_max], dtype=np.float32)
        self.dynamics = CartPoleDynamics(cfg)
        self.goal = np.array([cfg.goal_x, 0.0], dtype=np.float32)
        self.tolerance = np.array([cfg.goal_tolerance_x, cfg.goal_tolerance_theta])
        self.start_state = np.zeros(4)  # x_I: cart at rest at the origin, pole upright
        self.start_noise = np.asarray(cfg.start_noise, dtype=np.float64)
        self.bounds = np.array([cfg.bounds_low, cfg.bounds_high], dtype=np.float64)
        self.rng = np.random.default_rng(seed)  # start-state draws S when reset() gets no states
        self.states = np.tile(self.start_state, (self.num_envs, 1))
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        self.failed = np.zeros(self.num_envs, dtype=bool)

    # --- GoalEnv --------------------------------------------------------------------------
    def sample_start(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """S: the test-time start distribution, x_I plus uniform noise."""
        return self.start_state + rng.uniform(-1.0, 1.0, size=(n, 4)) * self.start_noise

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """U: uniform over the state bounds (Kakade & Langford's uniform restart distribution)."""
        return rng.uniform(self.bounds[0], self.bounds[1], size=(n, 4))

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """0 with the cart within goal_tolerance_x of the goal's x and the pole up (|theta| <= goal_tolerance_theta), else -1.

        The goal's angle is ignored: the desired goal's is 0 (up) anyway, and a HER-relabelled goal's
        is whatever angle that later step had, often a falling pole's; rewarding the arrival at *that*
        angle would make toppling the pole a goal HER trains for (see the module doc)."""
        ag, g = np.asarray(achieved_goal, dtype=np.float64), np.asarray(desired_goal, dtype=np.float64)
        dx = np.abs(ag[..., 0] - g[..., 0])
        # The pole must be up, whatever angle a relabelled goal carries: HER must not make a fallen pole a goal.
        up = np.abs(wrap_angle(ag[..., 1])) <= self.tolerance[1]
        inside = (dx <= self.tolerance[0]) & up
        return -(~inside).astype(np.float32)

    def reset(self, states: np.ndarray | None = None, mask: np.ndarray | None = None) -> dict[str, np.ndarray]:
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if states is None:
            states = self.sample_start(self.rng, len(idx))
        states = np.asarray(states, dtype=np.float64).reshape(len(idx), 4)
        if not np.all(np.isfinite(states)):
            raise InvalidStateError("CartPole reset state: every coordinate must be finite")
        self.states[idx] = states
        self.t[idx] = 0
        self.failed[idx] = self.out_of_bounds(states)
        return self.observe()

    def step(self, action: np.ndarray) -> Step:
        action = np.asarray(action, dtype=np.float64).reshape(self.num_envs, 1)
        # Failed envs stay frozen where they left the bounds (absorbing); the others step and may fail now.
        self.states = np.where(self.failed[:, None], self.states, self.dynamics(self.states, action))
        self.failed |= self.out_of_bounds(self.states)
        self.t += 1
        obs = self.observe()
        reward = self.compute_reward(obs["achieved_goal"], obs["desired_goal"])
        fault = ~np.all(np.isfinite(self.states), axis=1)
        return Step(
            obs=obs["observation"],
            achieved_goal=obs["achieved_goal"],
            desired_goal=obs["desired_goal"],
            reward=reward,
            done=(self.t >= self.horizon) | fault,
            success=(reward == 0) & ~fault & ~self.failed,
            fault=fault,
        )

    def observe(self) -> dict[str, np.ndarray]:
        s = self.states
        obs = np.stack([s[:, 0], s[:, 1], np.sin(s[:, 2]), np.cos(s[:, 2]), s[:, 3]], axis=1)
        return {
            "observation": obs.astype(np.float32),
            "achieved_goal": achieved_goal(s).astype(np.float32),
            "desired_goal": np.tile(self.goal, (self.num_envs, 1)),
        }

    def get_states(self) -> np.ndarray:
        return self.states.copy()

    def close(self) -> None:
        pass

    # --- helpers for iLQR and the study ----------------------------------------------------
    def out_of_bounds(self, states: np.ndarray) -> np.ndarray:
        """Whether C-states [..., 4] have failed: the cart off the track or the pole fallen (x or theta outside the bounds)."""
        s = np.asarray(states)
        x, th = s[..., 0], wrap_angle(s[..., 2])
        return ~((x >= self.bounds[0, 0]) & (x <= self.bounds[1, 0]) & (th >= self.bounds[0, 2]) & (th <= self.bounds[1, 2]))

    def successful(self, trajectories: np.ndarray) -> np.ndarray:
        """Whether trajectories [..., T+1, 4] (rolled out without the env, e.g. pi*'s) succeed: never out of
        bounds and in the goal region at the last step, the test `step` applies."""
        traj = np.asarray(trajectories)
        return self.in_goal(traj[..., -1, :]) & ~self.out_of_bounds(traj).any(axis=-1)

    def in_goal(self, states: np.ndarray) -> np.ndarray:
        """Whether C-states [..., 4] are in the goal region (the success test of the last step)."""
        return self.compute_reward(achieved_goal(states), np.broadcast_to(self.goal, np.shape(states)[:-1] + (2,))) == 0


def achieved_goal(states: np.ndarray) -> np.ndarray:
    """(x, wrapped theta) of C-states [..., 4]."""
    s = np.asarray(states)
    return np.stack([s[..., 0], wrap_angle(s[..., 2])], axis=-1)

