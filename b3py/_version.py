"""The version, in a module of its own: every layer may read it without importing the package's
facade (``b3py/__init__.py``), which imports the layers."""

__version__ = "0.1.0"
