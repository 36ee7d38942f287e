"""What a Windows Python lacks of POSIX, taken away from this Linux one: on PYTHONPATH, a child process then
fails where the project would use one of them on Windows without a fallback (tests/test_windows_like.py).

Only the standard library's POSIX-only names the project could reach: SIGHUP and the other POSIX signals,
poll/epoll, fork, set_blocking (Python before 3.12 on Windows), SocketCAN, resource (recvmsg stays: a
method of the C socket type cannot be taken away). Third
parties choose their Windows modules by os.name, which stays "posix" here, so their POSIX modules stay.
"""

import os
import select
import signal
import socket
import sys

for name in ("SIGHUP", "SIGKILL", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGPIPE", "SIGCHLD", "SIGQUIT"):
    if hasattr(signal, name):
        delattr(signal, name)
for name in ("poll", "POLLIN", "POLLOUT", "POLLERR", "POLLHUP", "POLLPRI", "POLLNVAL", "epoll", "EPOLLIN"):
    if hasattr(select, name):
        delattr(select, name)
for name in ("fork", "forkpty", "set_blocking", "get_blocking", "killpg", "setsid", "getpgid"):
    if hasattr(os, name):
        delattr(os, name)
for name in ("AF_CAN", "CAN_RAW", "SOL_CAN_RAW", "SO_TIMESTAMPING"):
    if hasattr(socket, name):
        delattr(socket, name)
sys.modules["resource"] = None  # type: ignore[assignment]  # import fails, as on Windows
