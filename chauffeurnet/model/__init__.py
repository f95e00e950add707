"""ChauffeurNet model: FeatureNet, AgentRNN, PerceptionRNN, Road Mask Net and their assembly."""

from chauffeurnet.model.agentrnn import AgentRNN, AgentRNNOutput
from chauffeurnet.model.chauffeurnet import TRAINING_HEADS, ChauffeurNet, ChauffeurNetOutput
from chauffeurnet.model.featurenet import FeatureNet
from chauffeurnet.model.heatmap import decode_waypoints, to_float_raster, waypoint_cells
from chauffeurnet.model.perception import PerceptionRNN
from chauffeurnet.model.presets import PRESET_NAMES, model_preset
from chauffeurnet.model.roadmask import RoadMaskNet

__all__ = [
    "PRESET_NAMES",
    "TRAINING_HEADS",
    "AgentRNN",
    "AgentRNNOutput",
    "ChauffeurNet",
    "ChauffeurNetOutput",
    "FeatureNet",
    "PerceptionRNN",
    "RoadMaskNet",
    "decode_waypoints",
    "model_preset",
    "to_float_raster",
    "waypoint_cells",
]
