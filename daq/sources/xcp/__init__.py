"""ECU variables into the recorder over XCP DAQ: ``source.XcpSource`` (pyxcp master), ``plan`` (ODT
lists from the A2L), ``policy`` (collecting DAQ packets), ``clock_map`` (ECU clock to host time),
``stats`` (per-raster loss counts), ``options`` (the ``daq record`` options)."""
