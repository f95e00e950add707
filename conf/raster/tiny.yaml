# tests only: 64x64 at 1.25 m/px (the same 80 m field of view)
preset: tiny
overrides: {}   # any RasterConfig field, e.g. +raster.overrides.pixel_size_m=0.5
