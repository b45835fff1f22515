"""lart_mini: a small PyTorch re-interpretation of LART (NeurIPS 2023) for 3D motion transfer.

    model = lart_mini.load_pretrained()
    out = lart_mini.transfer(model, driving (T, N1, 3), target (N2, 3))   # (T, N2, 3), metres

A re-interpretation, not a reproduction: the official LART repository holds no code.
"""
from lart_mini.network.config import LARTConfig
from lart_mini.network.losses import edge_loss, laplacian_loss, latent_metric_loss, pmd, reconstruction_loss
from lart_mini.network.model import LART
from lart_mini.pipeline.checkpoint import CheckpointError, load_model, save_checkpoint
from lart_mini.pipeline.evaluation import evaluate
from lart_mini.pipeline.inference import denoise, interpolate, load_pretrained, transfer
from lart_mini.pipeline.run_config import TrainConfig
from lart_mini.pipeline.training import train

__all__ = [
    "LART", "LARTConfig", "TrainConfig", "train", "evaluate", "transfer", "interpolate", "denoise",
    "load_pretrained", "load_model", "save_checkpoint", "CheckpointError", "pmd", "reconstruction_loss",
    "edge_loss", "laplacian_loss", "latent_metric_loss",
]
