# ChauffeurNet(**model_preset("cpu"), **overrides): see chauffeurnet/model/presets.py
preset: cpu
teacher_forcing: false
overrides: {}   # any ChauffeurNet constructor keyword, e.g. +model.overrides.feature_channels=48
