"""The catalogue of agents the thesis uses (Table 4.1) and compares in chapter 7 (Table 7.2).

Where an agent is implemented, its table row is *derived* from the implementation: the
policy type of an SB3 algorithm comes from its base class (on-policy vs off-policy), the
horizon method from the horizon rule object the model is configured with. Agents not yet
built in the workbook say so in ``implementation``; their rows are the thesis' description.
"""

from __future__ import annotations

from dataclasses import dataclass

from stable_baselines3 import A2C, DDPG, DQN, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon, FixedHorizon

NOT_YET = "not yet in the workbook"


@dataclass(frozen=True)
class Algorithm:
    name: str  # as the thesis writes it
    abbrev: str
    model_type: str  # "Model-Free" | "Model-Based"
    policy_type: str  # "On-Policy" | "Off-Policy"
    implementation: str  # where the workbook takes it from


def sb3_algorithm(cls: type[BaseAlgorithm], name: str) -> Algorithm:
    """An SB3 algorithm's row, its policy type read off SB3's class hierarchy."""
    if issubclass(cls, OnPolicyAlgorithm):
        policy = "On-Policy"
    elif issubclass(cls, OffPolicyAlgorithm):
        policy = "Off-Policy"
    else:  # pragma: no cover - every SB3 algorithm is one of the two
        raise TypeError(f"{cls.__name__} is neither on- nor off-policy")
    # Every SB3 algorithm learns values/policies directly from experience: model-free.
    return Algorithm(name, cls.__name__, "Model-Free", policy,
                     f"stable_baselines3.{cls.__name__}")


ALGORITHMS: dict[str, Algorithm] = {
    "PPO": sb3_algorithm(PPO, "Proximal Policy Optimization"),
    "A2C": sb3_algorithm(A2C, "Advantage Actor-Critic"),
    "DQN": sb3_algorithm(DQN, "Deep Q-Network"),
    "SAC": sb3_algorithm(SAC, "Soft Actor-Critic"),
    "DDPG": sb3_algorithm(DDPG, "Deep Deterministic Policy Gradient"),
    "TD3": sb3_algorithm(TD3, "Twin Delayed DDPG"),
    # DreamerV3 learns from replayed experience inside a learned world model (§4.5.6).
    "DreamerV3": Algorithm("DreamerV3", "DreamerV3", "Model-Based", "Off-Policy",
                           "thesis_lib.agents.dreamer.DreamerV3"),
}

#: The algorithms of Table 4.1, in the thesis' order.
TABLE_4_1 = ("PPO", "A2C", "DQN", "SAC", "DDPG", "DreamerV3")


@dataclass(frozen=True)
class ComparedModel:
    """One model of chapter 7's comparison."""

    name: str
    algorithm: Algorithm
    horizon: FixedHorizon | AdaptiveHorizon | None = None
    recurrent_unit: str | None = None  # of the world model / predictor
    predictor: bool = False  # a learned predictor added to a model-free learner
    implementation: str = NOT_YET

    @property
    def category(self) -> str:
        """Model-Free, Model-Based, or Hybrid (model-free learner + learned predictor)."""
        return "Hybrid" if self.predictor else self.algorithm.model_type

    @property
    def horizon_method(self) -> str:
        return self.horizon.method if self.horizon is not None else "N/A"


_A = ALGORITHMS
_HYBRID = "thesis_lib.agents.adaptive_sac (SB3 SAC + PredictiveHorizonWrapper)"
CH7_MODELS: tuple[ComparedModel, ...] = (
    ComparedModel("SAC", _A["SAC"], implementation=_A["SAC"].implementation),
    ComparedModel("PPO", _A["PPO"], implementation=_A["PPO"].implementation),
    ComparedModel("TD3", _A["TD3"], implementation=_A["TD3"].implementation),
    ComparedModel("DDPG", _A["DDPG"], implementation=_A["DDPG"].implementation),
    # DreamerV3 imagines a fixed 15 steps ahead (Hafner et al.); its RSSM cell is a GRU.
    ComparedModel("DreamerV3", _A["DreamerV3"], FixedHorizon(15), "GRU",
                  implementation=_A["DreamerV3"].implementation + "(cell='gru')"),
    ComparedModel("DreamerV3 + CGLSTM", _A["DreamerV3"], FixedHorizon(15), "CGLSTM",
                  implementation=_A["DreamerV3"].implementation + "(cell='cglstm')"),
    ComparedModel("SAC + CGLSTM (Fixed Horizon)", _A["SAC"], FixedHorizon(8), "CGLSTM",
                  predictor=True, implementation=_HYBRID),
    ComparedModel("Proposed: SAC + CGLSTM (Adaptive Horizon)", _A["SAC"],
                  AdaptiveHorizon(SET_B), "CGLSTM", predictor=True, implementation=_HYBRID),
)
