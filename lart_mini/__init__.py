"""lart_mini: a small PyTorch re-interpretation of LART (NeurIPS 2023)."""

from .config import LARTConfig
from .model import LART
