# python -m chauffeurnet.render episode=PATH [frames=[0,-1]] [out=DIR] [preset=cpu]
episode: ???              # a saved Episode (.npz)
frames: [0, -1]           # frame indices; negative ones count from the end
out: renders              # directory for <episode>_f<frame>_composite.png / _mosaic.png
preset: cpu               # raster preset: paper | cpu
rotation_deg: 0.0         # turn the view about the ego (positive: counter-clockwise on screen)
hydra:
  output_subdir: null
  run:
    dir: outputs/render/${now:%Y-%m-%d_%H-%M-%S}
