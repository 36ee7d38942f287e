"""Data sources of the recorder, one folder per transport: ``can/`` (frames) and ``xcp/`` (ECU DAQ),
both feeding the writer through ``base.Sink``."""
