"""The agents of the thesis: the algorithm catalogue (Tables 4.1, 7.2) and the
prediction-horizon rules of chapter 7 (Table 7.1)."""

from thesis_lib.agents.catalogue import ALGORITHMS, CH7_MODELS, Algorithm, ComparedModel
from thesis_lib.agents.horizon import SET_A, SET_B, AdaptiveHorizon, FixedHorizon

__all__ = ["ALGORITHMS", "CH7_MODELS", "SET_A", "SET_B", "AdaptiveHorizon", "Algorithm",
           "ComparedModel", "FixedHorizon"]
