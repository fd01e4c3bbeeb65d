"""Text-driven head-motion synthesis: text, timings, embeddings, motion, corpus, models.

This package does not import Django. Its command-line entry point is ``python -m synthesis``.
"""

FPS = 25
"""Frame rate the models work at (frames per second)."""
