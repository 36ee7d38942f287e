"""What ``daq`` (acquisition) and ``postproc`` (analysis) share, by public names.

``records`` (the columnar batches every part exchanges), ``errors`` (one exit code per
kind of user error), ``runfile`` (MCAP and MF4 run files, reader and writer side by side),
``testsheet`` (NAME.test.toml), ``codec`` (DBC layouts for vectorized packing and
decoding), ``cli`` (subcommand discovery) and ``shipped`` (the DBC, A2L and engine file
installed with the package). Neither daq nor postproc imports the other's internals.
"""
