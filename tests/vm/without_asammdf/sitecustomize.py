"""On the guest's PYTHONPATH (tests/test_vm_record.py): ``import asammdf`` fails, as where it is not installed.

python-can imports asammdf for its MF4 logger whenever it is installed, and asammdf pulls in pandas
and more: ~40 s of imports per Python process under the VM's TCG, in every ``daq record`` and
``daq simulate`` there, none of it used (the guest records MCAP; python-can then leaves MF4 out).
Python imports ``sitecustomize`` at start-up from its path.
"""

import sys

sys.modules["asammdf"] = None  # the import system then raises ImportError
