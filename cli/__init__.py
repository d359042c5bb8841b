"""The b3py command line (installed as the ``b3py.cli`` package)."""
