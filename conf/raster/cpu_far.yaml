# 200 x 328 px at 0.4 m/px: the cpu preset stretched to 115.2 m ahead (16 m behind).
preset: cpu_far
overrides: {}   # any RasterConfig field, e.g. +raster.overrides.pixel_size_m=0.5
