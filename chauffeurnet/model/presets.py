"""Named model sizes: plain keyword dicts for ``ChauffeurNet(**model_preset(name))``.

All numbers are ours (the paper gives no layers). Both full presets give a 50 x 50 heatmap:
the cpu preset (200 x 200 px at 0.4 m/px) at stride 4, the paper preset (400 x 400 px at
0.2 m/px) at stride 8, so AgentRNN, which runs 10 times, costs the same at both and one heatmap
cell is 1.6 m either way. Widths were sized aiming at >= 50 training samples/s at the cpu preset
on 2 CPU cores; measured figures in chauffeurnet/model/README.md. The recurrent heads dominate
training time (20 full-map steps per sample, memory-bound), so PerceptionRNN, an auxiliary task,
is half as wide as AgentRNN.
"""

from __future__ import annotations

from typing import Any

# The paper and cpu presets share every width: only the input size and the stride differ.
_FULL_WIDTHS: dict[str, Any] = dict(
    feature_widths=(32, 48, 64, 96),
    feature_blocks=1,
    feature_channels=32,
    agent_width=16,
    perception_width=8,
    road_mask_width=16,
)

_PRESETS: dict[str, dict[str, Any]] = {
    "paper": dict(image_size_px=(400, 400), stride=8, **_FULL_WIDTHS),
    "cpu": dict(image_size_px=(200, 200), stride=4, **_FULL_WIDTHS),
    # 328 x 200 px (115 m ahead): one more level (stride 64) so that the features at the ego's
    # cell see the whole 115 m; the four levels of "cpu" reach 69 m ahead of it
    # (experiments/diagnostics/receptive_field.py).
    "cpu_far": dict(image_size_px=(328, 200), stride=4,
                    **{**_FULL_WIDTHS, "feature_widths": (*_FULL_WIDTHS["feature_widths"], 128)}),
    # tests: 64 x 64 px -> 16 x 16 heatmap, a few thousand parameters
    "tiny": dict(
        image_size_px=(64, 64),
        stride=4,
        feature_widths=(8, 16),
        feature_blocks=1,
        feature_channels=8,
        agent_width=8,
        perception_width=4,
        road_mask_width=4,
    ),
}

PRESET_NAMES = tuple(_PRESETS)


def model_preset(name: str) -> dict[str, Any]:
    """Constructor keywords of preset ``name`` (one of PRESET_NAMES), a fresh copy."""
    if name not in _PRESETS:
        raise KeyError(f"unknown model preset {name!r}; known: {PRESET_NAMES}")
    return dict(_PRESETS[name])
