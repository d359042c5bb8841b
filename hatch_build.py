"""Build hook: a wheel carries cli/, schemas/ and trees/ inside the package (b3py/cli, ...).

An editable install gets none of them copied: it maps the b3py package alone, and the package
finds cli/, schemas/ and trees/ beside itself in the source tree (b3py/__init__.py, schemas.py,
trees.py), so edits to them take effect at once and no top-level ``cli`` module is installed.
"""

from __future__ import annotations

from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

INSIDE = {"cli": "b3py/cli", "schemas": "b3py/schemas", "trees": "b3py/trees"}


class CustomBuildHook(BuildHookInterface):
    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        if self.target_name == "wheel" and version == "standard":
            build_data["force_include"].update(INSIDE)
