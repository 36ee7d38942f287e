"""The simulated car's electronics, apart from its physics: ``signals`` (the DBC frames and ECU
rasters sampled from a run), ``memory`` (the ECU's memory image, the single source of the A2L that
``a2l_gen`` writes), ``xcp_slave`` (serves that memory over UDP, TCP and CAN), ``xcp_attach``
(starts the slaves ``daq simulate --xcp`` names) and ``publisher`` (paces a run out on a bus)."""
