# 200x200 at 0.4 m/px: the paper's 80 m field of view at a quarter of the pixels.
preset: cpu
overrides: {}   # any RasterConfig field, e.g. +raster.overrides.pixel_size_m=0.5
