# ChauffeurNet(**model_preset("tiny"), **overrides): see chauffeurnet/model/presets.py
preset: tiny
teacher_forcing: false
overrides: {}   # any ChauffeurNet constructor keyword, e.g. +model.overrides.feature_channels=48
