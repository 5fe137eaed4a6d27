"""Causal language models for robosr: loading (local paths, ``pkg:`` wheels, GGUF, LoRA adapters) and
grammar-constrained decoding.  Used by the agents and by training, so agents never import training.
Importing this package does not import torch."""
