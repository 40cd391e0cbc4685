"""Brake design diagrams of the seed, chapter 2 (numbers in :mod:`.diagrams`, figures in :mod:`.plots`)."""
