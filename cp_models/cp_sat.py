"""OR-Tools' CP-SAT Python API (`ortools.sat.python.cp_model`), imported without pandas.

cp_model imports pandas at its top for its `*_series` helpers (variables indexed by a DataFrame's
index), which Tessera never calls; importing pandas (and pyarrow under it) is about half of the
0.65 s that `import cp_model` costs on this machine, and every `tessera plan` pays it. At import
time cp_model only reads `pd.Index` and `pd.Series` (a type alias and annotations), so it is
imported against a stand-in that has just those two names. Afterwards its `pd` is a proxy that
imports the real pandas on first use, so the series helpers still work for whoever calls them.

If OR-Tools ever reads anything else of pandas at import, the stand-in fails and the module is
imported the ordinary way: slower, never wrong (tests/test_startup.py checks both the absence of
pandas and that the series helpers work).

Every module of cp_models takes `cp_model` from here: `from .cp_sat import cp_model`.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

__all__ = ["cp_model"]

_MODULE = "ortools.sat.python.cp_model"


class _PandasOnFirstUse:
    """Stands for the pandas module; the first attribute read imports it."""

    def __getattr__(self, name: str) -> Any:
        import pandas  # type: ignore[import-untyped]  # no stubs: only ever read through getattr

        return getattr(pandas, name)


def _imported() -> types.ModuleType:
    from ortools.sat.python import cp_model  # an import statement: `python -X importtime` lists it

    return cp_model


def _without_pandas() -> types.ModuleType:
    if _MODULE in sys.modules or "pandas" in sys.modules:
        return _imported()  # already paid for: nothing to save
    stand_in = types.ModuleType("pandas", "a stand-in while cp_model is imported (cp_models/cp_sat.py)")
    stand_in.Index = type("Index", (), {})  # type: ignore[attr-defined]
    stand_in.Series = type("Series", (), {})  # type: ignore[attr-defined]
    sys.modules["pandas"] = stand_in
    try:
        module = _imported()
    except (AttributeError, ImportError):
        sys.modules.pop(_MODULE, None)  # half-imported against the stand-in: start again for real
        module = None
    finally:
        if sys.modules.get("pandas") is stand_in:
            del sys.modules["pandas"]
    if module is None:
        return _imported()
    module.pd = _PandasOnFirstUse()  # type: ignore[attr-defined]
    return module


if TYPE_CHECKING:  # the type checker reads OR-Tools' own annotations
    from ortools.sat.python import cp_model
else:
    cp_model = _without_pandas()
