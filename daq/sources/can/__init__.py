"""CAN frames into the recorder: ``source.CanSource`` reopens a failed bus and picks a receiver,
``rx_socketcan`` / ``rx_udp_multicast`` drain their sockets directly, ``rx_python_can`` reads any other
python-can backend; ``bus`` opens the bus a configuration names."""
