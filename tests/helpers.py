"""What several test files share (import as `from helpers import ...`; pytest puts tests/ on sys.path).

TINY: a LART small enough that a forward pass takes milliseconds, with every part present
(encoder, attention with a key subsample below N1, temporal Transformer, SPAdaIN decoder).
"""
TINY = dict(channels=8, encoder_widths=[6, 7], key_dim=5, temporal_heads=2, max_keys=64, metric_vertices=16)
