"""XCP transport layers of the simulated ECU: UDP and TCP (XCP on Ethernet) and CAN.

Each transport owns one ``ProtocolSession`` and one thread that receives commands;
DTOs and events are sent from the simulator's thread through ``send_packets``. XCP on Ethernet
frames every packet with a 4-byte header (LEN, CTR; Intel order), and several
packets may share one UDP datagram; XCP on CAN sends each packet as one frame with
no header (ASAM MCD-1 XCP part 3).
"""

from __future__ import annotations

import select
import socket
import struct
import threading
from abc import ABC, abstractmethod

import can

from daq.sim.ecu.xcp_slave.protocol import CONNECT, ProtocolSession

ETH_HEADER = struct.Struct("<HH")
MAX_DATAGRAM = 1472  # UDP payload on a 1500-byte MTU
CAN_EXTENDED_FLAG = 0x8000_0000  # XCP convention in A2L ids: bit 31 marks a 29-bit identifier


def split_eth(buffer: bytes) -> tuple[list[bytes], bytes]:
    """Whole XCP-on-Ethernet packets in ``buffer`` and the incomplete rest (TCP streams)."""
    packets, offset = [], 0
    while offset + ETH_HEADER.size <= len(buffer):
        length, _ = ETH_HEADER.unpack_from(buffer, offset)
        end = offset + ETH_HEADER.size + length
        if end > len(buffer):
            break
        packets.append(buffer[offset + ETH_HEADER.size:end])
        offset = end
    return packets, buffer[offset:]


class SlaveTransport(ABC):
    def __init__(self, session: ProtocolSession) -> None:
        self.session = session
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._run, name=type(self).__name__, daemon=True)

    def start(self) -> None:
        self._thread.start()

    @abstractmethod
    def _run(self) -> None: ...

    @abstractmethod
    def send_packets(self, packets: list[bytes]) -> None:
        """Packets the slave sends on its own (DTOs, events) to the connected master."""

    def drop_master(self) -> None:
        """Forget the connected master (ECU reset)."""

    def close(self) -> None:
        self._closed.set()
        self._thread.join(timeout=2.0)


class _EthTransport(SlaveTransport):
    def __init__(self, session: ProtocolSession) -> None:
        super().__init__(session)
        self._ctr = 0
        self._send_lock = threading.Lock()

    def _frame(self, packet: bytes) -> bytes:
        frame = ETH_HEADER.pack(len(packet), self._ctr) + packet
        self._ctr = (self._ctr + 1) & 0xFFFF
        return frame

    def _datagrams(self, packets: list[bytes]) -> list[bytes]:
        """Packets framed and packed into as few datagrams as fit the MTU."""
        grams: list[bytes] = []
        current = bytearray()
        for packet in packets:
            frame = self._frame(packet)
            if current and len(current) + len(frame) > MAX_DATAGRAM:
                grams.append(bytes(current))
                current = bytearray()
            current += frame
        if current:
            grams.append(bytes(current))
        return grams


class UdpTransport(_EthTransport):
    """XCP on UDP: replies go to the sender; DTOs to whoever CONNECTed last."""

    def __init__(self, session: ProtocolSession, host: str, port: int) -> None:
        super().__init__(session)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((host, port))
        self._sock.settimeout(0.1)
        self.port = self._sock.getsockname()[1]
        self._master: tuple[str, int] | None = None

    def _run(self) -> None:
        while not self._closed.is_set():
            try:
                data, address = self._sock.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            packets, _ = split_eth(data)
            for packet in packets:
                responses = self.session.handle(packet)
                if packet[:1] == bytes((CONNECT,)) and self.session.connected:
                    self._master = address
                self._send(responses, address)

    def _send(self, packets: list[bytes], address: tuple[str, int] | None) -> None:
        if not packets or address is None:
            return
        with self._send_lock:
            for gram in self._datagrams(packets):
                try:
                    self._sock.sendto(gram, address)
                except OSError:
                    return

    def send_packets(self, packets: list[bytes]) -> None:
        self._send(packets, self._master)

    def drop_master(self) -> None:
        self._master = None

    def close(self) -> None:
        super().close()
        self._sock.close()


class TcpTransport(_EthTransport):
    """XCP on TCP: one master at a time; a reset closes its connection, as a reboot would."""

    def __init__(self, session: ProtocolSession, host: str, port: int) -> None:
        super().__init__(session)
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._listener.bind((host, port))
        self._listener.listen(1)
        self.port = self._listener.getsockname()[1]
        self._client: socket.socket | None = None

    def _run(self) -> None:
        buffer = b""
        while not self._closed.is_set():
            client = self._client
            watched = [self._listener] + ([client] if client is not None else [])
            try:
                readable, _, _ = select.select(watched, [], [], 0.1)
            except (OSError, ValueError):  # a socket closed under us by drop_master/close
                buffer = b""
                continue
            if self._listener in readable:
                self.drop_master()
                try:
                    accepted, _ = self._listener.accept()
                except OSError:
                    return
                accepted.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                self._client, buffer = accepted, b""
                continue
            if client is not None and client in readable:
                try:
                    data = client.recv(65536)
                except OSError:
                    data = b""
                if not data:
                    self.session.reset()  # the master went away: its session ends
                    self.drop_master()
                    buffer = b""
                    continue
                packets, buffer = split_eth(buffer + data)
                for packet in packets:
                    self._send(self.session.handle(packet))

    def _send(self, packets: list[bytes]) -> None:
        client = self._client
        if not packets or client is None:
            return
        with self._send_lock:
            try:
                client.sendall(b"".join(self._frame(p) for p in packets))
            except OSError:
                pass  # the receive loop notices the dead connection

    def send_packets(self, packets: list[bytes]) -> None:
        self._send(packets)

    def drop_master(self) -> None:
        client, self._client = self._client, None
        if client is not None:
            try:
                client.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            client.close()

    def close(self) -> None:
        super().close()
        self.drop_master()
        self._listener.close()


class CanTransport(SlaveTransport):
    """XCP on CAN: commands on ``rx_id`` (CAN_ID_MASTER), everything else on ``tx_id``."""

    def __init__(self, session: ProtocolSession, bus: can.BusABC, rx_id: int, tx_id: int) -> None:
        super().__init__(session)
        self._bus = bus
        self._rx_id, self._rx_extended = rx_id & ~CAN_EXTENDED_FLAG, bool(rx_id & CAN_EXTENDED_FLAG)
        self._tx_id, self._tx_extended = tx_id & ~CAN_EXTENDED_FLAG, bool(tx_id & CAN_EXTENDED_FLAG)
        self._send_lock = threading.Lock()

    def _run(self) -> None:
        while not self._closed.is_set():
            try:
                message = self._bus.recv(0.1)
            except (can.CanError, OSError, ValueError):
                if self._closed.is_set():
                    return
                continue
            if (message is None or message.arbitration_id != self._rx_id
                    or message.is_extended_id != self._rx_extended or message.is_error_frame):
                continue
            self.send_packets(self.session.handle(bytes(message.data)))

    def send_packets(self, packets: list[bytes]) -> None:
        with self._send_lock:
            for packet in packets:
                try:
                    self._bus.send(can.Message(arbitration_id=self._tx_id, is_extended_id=self._tx_extended,
                                               data=packet))
                except can.CanError:
                    return  # bus off or queue full: the DTO is lost, as on a real bus
