"""Using the network: training, inference (transfer, interpolate, denoise), evaluation, checkpoints.
"""
