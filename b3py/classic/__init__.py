"""The classic Behavior3 file formats: reading and detecting every editor format, the checks,
building trees against the registry of node classes, writing editor 0.3.0 JSON, upgrading 0.1.x
files, and drawing trees as text. Imports ``base``, ``core``, ``learning`` and ``v2`` (a v2 file
given to the classic loader is recognised and handed on).
"""
