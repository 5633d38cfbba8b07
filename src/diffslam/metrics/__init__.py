"""Evaluation metrics: trajectory errors (evo), Chamfer distance, ground segmentation (GndNet's protocol)."""
