"""The paper's numbers as data (paper), the statistics over runs (stats) and the normalised return scale (scale)."""
