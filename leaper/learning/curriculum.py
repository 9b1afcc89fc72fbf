"""Which plan state an episode starts from: the paper's uniform draw, or a frontier curriculum.

Algorithm 1 draws a planned reset state uniformly from the plan xi_P (`reset.plan_sampling=uniform`).
On a long plan (Env 3: ~100 states) each state then gets ~0.5 % of the episodes, and the policy's
competence creeps back from the goal end of the plan slowly: the states just before the learned
part are where learning can happen, and they get no more episodes than those already mastered or
still hopeless. `frontier` (beyond the paper; reverse curriculum, Florensa et al. 2017; goals of
intermediate difficulty, Florensa et al. 2018) weights each plan state by p (1 - p), p its running
success estimate, so the draws concentrate where success is neither 0 nor 1, and mixes in a
uniform share (`frontier_floor`) so that no state is ever starved.

The estimate (both modes keep it, so a uniform run shows its frontier too) comes from the training
episodes that started at each state (exploration noise included), counted with a forgetting factor
of 1 - 1/`frontier_memory` per recorded plan episode, and smoothed over neighbouring plan states
with a Gaussian kernel of `frontier_bandwidth` states (neighbours of a plan are neighbours in state
space; one state alone gets too few episodes to estimate). A Beta(0.5, 0.5)-like prior makes an
unvisited state count as p = 0.5, i.e. as interesting.

The *frontier* reported in metrics.csv is the earliest plan state from which every later state's
estimate is >= 0.5: it should move from the end of the plan towards its start as learning goes on.
One failing segment in the middle of the plan holds the frontier back however much is learned before
it, so metrics.csv also counts the *learned* states, those whose estimate is >= 0.5 wherever they are.
"""

from __future__ import annotations

import numpy as np

from leaper.errors import ConfigError

PLAN_SAMPLING = ("uniform", "frontier")
PRIOR = 0.5  # pseudo-successes and pseudo-failures of every state's estimate
LEARNED = 0.5  # an estimate at or above this counts a state as learned (the frontier and the learned count)


class PlanStateSampler:
    """Draws plan-state indices and keeps the per-state success estimate (see the module doc).

    A reset source of `ResetDistribution` (it has `states` and `sample_indices`); the trainer
    reports each finished episode that started from a plan state through `record`.
    """

    def __init__(self, states: np.ndarray, mode: str = "uniform", floor: float = 0.2, bandwidth: float = 3.0,
                 memory: float = 500.0):
        states = np.asarray(states, dtype=np.float64)
        if states.ndim < 2 or len(states) == 0:
            raise ConfigError(f"a reset source of plan states needs a non-empty array [k, ...], got shape {states.shape}")
        if mode not in PLAN_SAMPLING:
            raise ConfigError(f"reset.plan_sampling={mode!r}: must be one of {', '.join(PLAN_SAMPLING)}")
        self.states, self.mode = states, mode
        self.floor, self.memory = float(floor), float(memory)
        k = len(states)
        d = np.arange(k)[:, None] - np.arange(k)[None, :]
        self.kernel = np.exp(-0.5 * (d / max(float(bandwidth), 1e-9)) ** 2) if bandwidth > 0 else np.eye(k)
        self.successes = np.zeros(k)
        self.episodes = np.zeros(k)
        self.started = np.zeros(k, dtype=np.int64)  # episodes started at each state, never forgotten

    def __len__(self) -> int:
        return len(self.states)

    # --- estimates --------------------------------------------------------------------------
    def estimates(self) -> np.ndarray:
        """Smoothed success estimate of every plan state, in [0, 1]."""
        return (self.kernel @ self.successes + PRIOR) / (self.kernel @ self.episodes + 2 * PRIOR)

    def probabilities(self) -> np.ndarray:
        """Probability of drawing each plan state."""
        k = len(self)
        if self.mode == "uniform":
            return np.full(k, 1.0 / k)
        p = self.estimates()
        w = p * (1.0 - p)
        return (1.0 - self.floor) * w / w.sum() + self.floor / k

    def frontier(self, threshold: float = LEARNED) -> int:
        """Earliest plan state from which every later state's estimate is >= threshold (len if none)."""
        below = np.flatnonzero(self.estimates() < threshold)
        return int(below[-1]) + 1 if len(below) else 0

    def learned(self, threshold: float = LEARNED) -> int:
        """How many plan states have an estimate >= threshold, wherever they lie on the plan."""
        return int((self.estimates() >= threshold).sum())

    # --- ResetDistribution source -------------------------------------------------------------
    def sample_indices(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.mode == "uniform":
            return rng.integers(0, len(self), size=n)  # the same draws as a plain uniform source
        return rng.choice(len(self), size=n, p=self.probabilities())

    def record(self, indices: np.ndarray, successes: np.ndarray) -> None:
        """Episodes that started at `indices` ended with `successes` (in the order they finished)."""
        keep = 1.0 - 1.0 / self.memory
        for i, s in zip(np.asarray(indices, dtype=np.int64), np.asarray(successes, dtype=bool)):
            self.successes *= keep
            self.episodes *= keep
            self.successes[i] += float(s)
            self.episodes[i] += 1.0
            self.started[i] += 1

    # --- checkpoints --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {"successes": self.successes.tolist(), "episodes": self.episodes.tolist(), "started": self.started.tolist()}

    def load_state_dict(self, state: dict) -> None:
        for key in ("successes", "episodes", "started"):
            value = np.asarray(state[key], dtype=getattr(self, key).dtype)
            if value.shape != getattr(self, key).shape:
                raise ValueError(f"plan-state curriculum of {len(value)} states, but the plan has {len(self)}")
            setattr(self, key, value)
