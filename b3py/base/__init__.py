"""The base layer: what every other layer uses. The error hierarchy (``errors``), atomic file
writes (``atomic``), reading JSON safely (``jsonfile``) and the schema checks (``schemas``, with
``validity``'s fast yes/no). Imports nothing else of b3py.
"""
