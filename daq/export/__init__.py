"""``daq export``: a run as Foxglove-plottable MCAP, CSV, Parquet or decoded MF4 (docs/export.md)."""
