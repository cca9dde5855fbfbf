"""Analysis of soilbag DEM runs: envelopes, bag tension, comparison with theory."""
