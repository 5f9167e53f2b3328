"""The predictive world models of chapters 2 and 5: a VAE that compresses an observation
into a latent ``z`` (:mod:`.vae`) and an LSTM that predicts the next state from the
current one and the action (:mod:`.rnn`), with their training on random-policy episodes
(:mod:`.train`)."""

from thesis_lib.world_models.rnn import LSTMWorldModel
from thesis_lib.world_models.vae import VAE, vae_loss

__all__ = ["VAE", "LSTMWorldModel", "vae_loss"]
