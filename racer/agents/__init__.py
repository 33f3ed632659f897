"""Brains: each maps observations (N, 6) to actions (N, 2) for N cars at once."""
