"""Traces and the viewer: the trace format (``trace``: the tracer, the writer, ``record``, the
line checks), v2 trees' traces (``v2``), and the replay page (``viewer``). Imports ``base``,
``core``, ``learning`` and ``v2``.
"""
