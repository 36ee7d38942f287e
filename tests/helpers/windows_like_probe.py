"""Prints what the Windows stand-in (tests/helpers/windows_like) left of POSIX: a check of the stand-in itself."""

import os
import select
import signal

print(f"SIGHUP:{hasattr(signal, 'SIGHUP')} poll:{hasattr(select, 'poll')} fork:{hasattr(os, 'fork')} "
      f"set_blocking:{hasattr(os, 'set_blocking')}")
