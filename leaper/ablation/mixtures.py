"""The paper's Lambda^{A=a}_{B,C} notation as weights of the one `ResetDistribution`.

Lambda^{A=a}_{B,C} "is the ratio of sampling from B and C, with the probability of sampling from A
fixed at a". We read the swept ratio r as B's share of the probability A leaves over:

    P(A) = a,   P(B) = (1 - a) * r,   P(C) = (1 - a) * (1 - r).

The three panels of the paper's CartPole figure, with the sources' names in `leaper.learning.reset`
(start = S, uniform = U, optimal = O):

    panel b: Lambda^{O=0}_{U,S}     P(O) = 0,    P(U) = r,          P(S) = 1 - r
    panel c: Lambda^{U=0}_{O,S}     P(U) = 0,    P(O) = r,          P(S) = 1 - r
    panel d: Lambda^{S=0.5}_{O,U}   P(S) = 0.5,  P(O) = 0.5 * r,    P(U) = 0.5 * (1 - r)

So r = 0 is "S alone" in panels b and c, and r = 1 is "U alone" (b) or "O alone" (c). Some
settings are the same mixture (b r=0 = c r=0; d r=0 = b r=0.5; d r=1 = c r=0.5): the study trains
each distinct mixture once per seed and reports it in every panel it belongs to.
"""

from __future__ import annotations

from dataclasses import dataclass

from leaper.learning.reset import OPTIMAL, START, UNIFORM

SYMBOL = {START: "S", UNIFORM: "U", OPTIMAL: "O"}


@dataclass(frozen=True)
class Panel:
    name: str
    fixed: str  # A: the source whose probability is held at `fixed_weight`
    fixed_weight: float  # a
    first: str  # B: gets the share r of the rest
    second: str  # C: gets the share 1 - r of the rest

    @property
    def label(self) -> str:
        """The panel's Lambda in LaTeX (matplotlib mathtext)."""
        return rf"$\Lambda^{{\mathbb{{{SYMBOL[self.fixed]}}}={self.fixed_weight:g}}}_{{\mathbb{{{SYMBOL[self.first]}}},\mathbb{{{SYMBOL[self.second]}}}}}$"

    @property
    def text(self) -> str:
        """The panel's Lambda in plain text, e.g. Lambda^{O=0}_{U,S}."""
        return f"Lambda^{{{SYMBOL[self.fixed]}={self.fixed_weight:g}}}_{{{SYMBOL[self.first]},{SYMBOL[self.second]}}}"

    def weights(self, ratio: float) -> dict[str, float]:
        """The ResetDistribution weights {start, uniform, optimal} of ratio r (B's share of 1 - a)."""
        rest = 1.0 - self.fixed_weight
        w = {self.fixed: self.fixed_weight, self.first: rest * ratio, self.second: rest * (1.0 - ratio)}
        return {name: float(w[name]) for name in (START, UNIFORM, OPTIMAL)}


PANELS: dict[str, Panel] = {
    "b": Panel("b", fixed=OPTIMAL, fixed_weight=0.0, first=UNIFORM, second=START),
    "c": Panel("c", fixed=UNIFORM, fixed_weight=0.0, first=OPTIMAL, second=START),
    "d": Panel("d", fixed=START, fixed_weight=0.5, first=OPTIMAL, second=UNIFORM),
}


def mixture_key(weights: dict[str, float]) -> tuple[float, float, float]:
    """A hashable identity of a mixture (S, U, O weights rounded): equal keys train identically."""
    return tuple(round(weights[name], 9) for name in (START, UNIFORM, OPTIMAL))
