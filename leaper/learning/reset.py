"""Reset distributions: the mixture of initial-state sources that LeaPER is about.

Algorithm 1 draws each episode's initial state s_0 from the plan xi_P with probability alpha and
from the task's start distribution S otherwise. The CartPole study of the paper mixes S with a
uniform distribution U and the optimal state-visitation distribution O (its Lambda^{A=a}_{B,C}
notation is a set of weights over these sources). `ResetDistribution` is that one mixture: named
sources, each either a sampler `f(rng, n) -> states [n, *state_shape]`, an array of states drawn
uniformly, or an indexed source of fixed states (`curriculum.PlanStateSampler`: the plan, drawn
uniformly or by the frontier curriculum, told how each episode from it ended), with probabilities.
Only the initial state changes: the desired goal stays the task's goal.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Union

import numpy as np

from leaper.errors import ConfigError
from leaper.learning.config import ResetConfig

StateSampler = Callable[[np.random.Generator, int], np.ndarray]
Source = Union[StateSampler, np.ndarray]

START, PLAN, UNIFORM, OPTIMAL = "start", "plan", "uniform", "optimal"


def uniform_over(states: np.ndarray) -> StateSampler:
    """A sampler drawing uniformly (with replacement) from a fixed set of states, e.g. a plan's."""
    states = np.asarray(states, dtype=np.float64)
    if states.ndim < 2 or len(states) == 0:
        raise ConfigError(f"a reset source of fixed states needs a non-empty array [k, ...], got shape {states.shape}")

    def sample(rng: np.random.Generator, n: int) -> np.ndarray:
        return states[rng.integers(0, len(states), size=n)].copy()

    return sample


class ResetDistribution:
    """A mixture over sources of initial states, with one weight per source.

    `sources` maps a name to a sampler or an array of states (drawn uniformly); `weights` maps the
    same names to non-negative weights that sum to 1 (sources of weight 0 may be left out of
    `sources`). `sample(rng, n)` draws n initial states and returns them with the index of the
    source each came from (`names[label]`).

    LeaPER: `ResetDistribution({"start": env.sample_start, "plan": plan.states}, {"start": 1 - a, "plan": a})`,
    or `ResetDistribution.from_config(reset_cfg, start=env.sample_start, plan=plan.states)`.
    CartPole study: the same with `uniform=` and `optimal=` samplers of its own.
    """

    def __init__(self, sources: Mapping[str, Source], weights: Mapping[str, float]):
        unknown = set(weights) - set(sources)
        missing = [k for k in unknown if weights[k] > 0]
        if missing:
            raise ConfigError(f"reset distribution: source(s) {', '.join(sorted(missing))} have weight > 0 but no states/sampler")
        w = {k: float(weights.get(k, 0.0)) for k in sources}
        if any(v < 0 or not np.isfinite(v) for v in w.values()):
            raise ConfigError(f"reset distribution: weights must be finite and >= 0, got {w}")
        total = sum(w.values())
        if abs(total - 1.0) > 1e-6:
            raise ConfigError(f"reset distribution: weights must sum to 1, got {total:g} ({w})")
        self.names: list[str] = list(sources)
        self.weights = np.array([w[k] for k in self.names]) / total
        self._samplers = [uniform_over(s) if isinstance(s, np.ndarray) else s for s in sources.values()]
        self._indexed = [s if hasattr(s, "sample_indices") else None for s in sources.values()]

    @classmethod
    def from_config(
        cls,
        cfg: ResetConfig,
        start: Source,
        plan: Source | None = None,
        uniform: Source | None = None,
        optimal: Source | None = None,
    ) -> "ResetDistribution":
        """The mixture of `reset.*`: plan alpha, U `uniform`, O `optimal`, and S the rest."""
        if isinstance(plan, np.ndarray):
            from leaper.learning.curriculum import PlanStateSampler

            plan = PlanStateSampler(plan, cfg.plan_sampling, cfg.frontier_floor, cfg.frontier_bandwidth, cfg.frontier_memory)
        weights = {PLAN: cfg.alpha, UNIFORM: cfg.uniform, OPTIMAL: cfg.optimal}
        weights[START] = max(0.0, 1.0 - sum(weights.values()))
        sources = {START: start, PLAN: plan, UNIFORM: uniform, OPTIMAL: optimal}
        for name in (PLAN, UNIFORM, OPTIMAL):
            if sources[name] is None:
                if weights[name] > 0:
                    key = "alpha" if name == PLAN else name
                    raise ConfigError(f"reset.{key}={weights[name]:g} needs {name} states, but none were given")
                del sources[name]
                del weights[name]
        return cls(sources, weights)

    def weight(self, name: str) -> float:
        return float(self.weights[self.names.index(name)]) if name in self.names else 0.0

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """n initial states [n, *state_shape] and their source labels [n] (indices into `names`)."""
        states, labels, _ = self.draw(rng, n)
        return states, labels

    def draw(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`sample`, plus each state's index within an indexed source (e.g. its plan step; -1 otherwise)."""
        labels = rng.choice(len(self.names), size=n, p=self.weights)
        out, index = None, np.full(n, -1, dtype=np.int64)
        for k, (sampler, indexed) in enumerate(zip(self._samplers, self._indexed)):
            idx = np.flatnonzero(labels == k)
            if len(idx) == 0:
                continue
            if indexed is not None:
                index[idx] = indexed.sample_indices(rng, len(idx))
                states = indexed.states[index[idx]]
            else:
                states = np.asarray(sampler(rng, len(idx)), dtype=np.float64)
            if out is None:
                out = np.empty((n, *states.shape[1:]))
            out[idx] = states
        return out, labels, index

    def source(self, name: str):
        """The source object of `name` (a sampler, or an indexed source), None if absent."""
        if name not in self.names:
            return None
        k = self.names.index(name)
        return self._indexed[k] if self._indexed[k] is not None else self._samplers[k]

    def record(self, labels: np.ndarray, indices: np.ndarray, successes: np.ndarray) -> None:
        """Tell the indexed sources how the episodes they started ended (the frontier curriculum learns from it)."""
        labels, indices, successes = (np.asarray(a).reshape(-1) for a in (labels, indices, successes))
        for k, indexed in enumerate(self._indexed):
            mine = (labels == k) & (indices >= 0)
            if indexed is not None and hasattr(indexed, "record") and mine.any():
                indexed.record(indices[mine], successes[mine])

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={w:.3g}" for k, w in zip(self.names, self.weights))
        return f"ResetDistribution({parts})"
