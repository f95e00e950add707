# ChauffeurNet(**model_preset("paper"), **overrides): see chauffeurnet/model/presets.py
preset: paper
teacher_forcing: false
overrides: {}   # any ChauffeurNet constructor keyword, e.g. +model.overrides.feature_channels=48
