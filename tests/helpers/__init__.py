"""What the test folders share, imported by name (``from tests.helpers.frames import mixed``); the
scripts among them (``sender``, ``runfile_child``, ``xcp_ecu``, ``xcp_ecu_driver``) run as
``python -m tests.helpers.NAME`` from the repo root."""
