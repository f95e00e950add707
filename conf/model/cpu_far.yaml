# ChauffeurNet(**model_preset("cpu_far"), **overrides): see chauffeurnet/model/presets.py
preset: cpu_far
teacher_forcing: false
overrides: {}
