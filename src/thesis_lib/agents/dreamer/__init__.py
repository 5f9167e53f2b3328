"""A compact DreamerV3 for vector observations, with the RSSM's GRU replaceable by the
causal CGLSTM (thesis §4.5.6, §7.3.4; Figure 7.4)."""

from thesis_lib.agents.dreamer.agent import DreamerV3
from thesis_lib.agents.dreamer.behavior import ActorCritic
from thesis_lib.agents.dreamer.cells import (
    CELLS,
    LayerNormCGLSTMCell,
    LayerNormGRUCell,
    make_cell,
)
from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.dreamer.distributions import (
    ReturnNormalizer,
    TwoHot,
    kl_loss,
    lambda_returns,
    sample_onehot,
    symexp,
    symlog,
    unimix,
)
from thesis_lib.agents.dreamer.replay import SequenceReplay
from thesis_lib.agents.dreamer.runs import train_dreamer, training_curve, training_seconds
from thesis_lib.agents.dreamer.world_model import RSSM, WorldModel

__all__ = ["CELLS", "RSSM", "ActorCritic", "DreamerConfig", "DreamerV3", "LayerNormCGLSTMCell",
           "LayerNormGRUCell", "ReturnNormalizer", "SequenceReplay", "TwoHot", "WorldModel",
           "kl_loss", "lambda_returns", "make_cell", "sample_onehot", "symexp", "symlog",
           "train_dreamer", "training_curve", "training_seconds", "unimix"]
