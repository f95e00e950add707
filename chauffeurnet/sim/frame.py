"""The one conversion from highway-env's screen frame to the project's world frame.

highway-env draws with y pointing down: at heading 0 the driver's right is +y and headings grow
clockwise on screen. ``rasterizer.scene`` uses a right-handed world frame (y up, headings
counter-clockwise). Mirroring y maps one onto the other: ``y_world = -y_hw`` and
``heading_world = -heading_hw``. Every reader of simulator state goes through these two
functions; nothing else in the project negates a y or a heading.
"""

from __future__ import annotations

import numpy as np


def xy_to_world(xy_hw: np.ndarray) -> np.ndarray:
    """Positions [..., 2] in highway-env's frame -> world frame (float64 copy)."""
    out = np.array(xy_hw, dtype=np.float64)
    out[..., 1] *= -1.0
    return out


def heading_to_world(heading_hw_rad: float | np.ndarray) -> float | np.ndarray:
    """Heading in highway-env's frame -> world heading, wrapped to [-pi, pi)."""
    h = -np.asarray(heading_hw_rad, dtype=np.float64)
    wrapped = (h + np.pi) % (2 * np.pi) - np.pi
    return float(wrapped) if wrapped.ndim == 0 else wrapped
