"""The paper's network: encoder, positional embedding, temporal mixing, attention, SPAdaIN decoder,
the LART model, its config and its losses (plus the surface weights and the training vertex subset).
"""
