# The paper's Table 1: 400x400 at 0.2 m/px, ego at column 200, row 320.
preset: paper
overrides: {}   # any RasterConfig field, e.g. +raster.overrides.pixel_size_m=0.5
