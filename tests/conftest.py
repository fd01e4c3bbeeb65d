"""Fixtures shared by every test package."""

import os
import random

import numpy as np
import pytest

# Offscreen rendering on Mesa's software rasteriser; set before anything imports OpenGL.
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


@pytest.fixture
def seed():
    """Seed Python, NumPy and (when installed) PyTorch; returns the seed."""
    value = 1234
    random.seed(value)
    np.random.seed(value)
    try:
        import torch

        torch.manual_seed(value)
    except ImportError:
        pass
    return value
