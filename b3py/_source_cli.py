"""In a source checkout or an editable install the command line lives in ``cli/`` beside the
package (a wheel installs it inside, as ``b3py/cli``): expose it as ``b3py.cli`` all the same,
without making a top-level ``cli`` module importable. Imported first by ``b3py/__init__.py``."""

from __future__ import annotations

import importlib.util
import os
import sys

_here = os.path.dirname(os.path.abspath(__file__))
_src = os.path.join(os.path.dirname(_here), "cli")
_name = __name__.rpartition(".")[0] + ".cli"
if (not os.path.isdir(os.path.join(_here, "cli")) and _name not in sys.modules
        and os.path.isfile(os.path.join(_src, "main.py"))):
    _spec = importlib.util.spec_from_file_location(
        _name, os.path.join(_src, "__init__.py"), submodule_search_locations=[_src])
    if _spec is not None and _spec.loader is not None:
        _mod = importlib.util.module_from_spec(_spec)
        sys.modules[_name] = _mod
        _spec.loader.exec_module(_mod)
