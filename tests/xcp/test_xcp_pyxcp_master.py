"""pyxcp, the master the recorder uses, against the slave on every transport."""

from __future__ import annotations

import logging
import struct

from pyxcp.config import create_application_from_config
from pyxcp.master import Master

from daq.sim.ecu.a2l_gen import CAN_ID_MASTER, CAN_ID_SLAVE, generate_a2l
from daq.sim.ecu.memory import ECU_VARIABLES


def master(ecu) -> Master:
    if ecu.transport == "can":
        import can
        transport = {"CAN": {"can_id_master": CAN_ID_MASTER, "can_id_slave": CAN_ID_SLAVE}}
        bus = can.Bus(interface="virtual", channel=ecu.can_channel)
    else:
        transport = {"Eth": {"host": "127.0.0.1", "port": ecu.port, "protocol": ecu.transport.upper()}}
        bus = None
    app = create_application_from_config({"Transport": transport, "General": {"disable_error_handling": True}},
                                         log_level=logging.CRITICAL)
    app.transport.layer = "CAN" if bus else "ETH"
    return Master("can" if bus else "eth", config=app, transport_layer_interface=bus)


def test_identification_upload_and_daq_info(ecu) -> None:
    ecu.memory.write_values({"IgnAngleAct": -2.5, "CatHeatActive": 1})
    with master(ecu) as x:
        reply = x.connect()
        assert reply.resource.daq and reply.maxCto == (8 if ecu.transport == "can" else 255)
        x.getCommModeInfo()
        assert x.identifier(1) == "ecu"
        assert x.identifier(4) == generate_a2l()  # the whole A2L, uploaded in slave block mode
        var = ECU_VARIABLES[0]
        assert struct.unpack("<f", x.shortUpload(4, var.address))[0] == -2.5
        x.setMta(ECU_VARIABLES[5].address)
        assert x.upload(1) == b"\x01"
        info = x.getDaqInfo()
        assert info["processor"]["maxDaq"] == 8 and info["processor"]["properties"]["timestampSupported"]
        assert [(c["name"], c["cycle"]) for c in info["channels"]] == [("10ms", 10), ("100ms", 100)]
        assert info["resolution"]["maxOdtEntrySizeDaq"] == (7 if ecu.transport == "can" else 255)
        ecu.slave.trigger_event(0, 2_500_000)
        assert x.getDaqClock().timestamp >= 2_500  # us since boot, from the last tick on
        x.disconnect()
