"""seqopt: start-up schedules for belt conveyors driven at several places along the belt.

Physics after Robinson (2016), *Dynamics of Open and Closed Belt Conveyor Systems
Incorporating Multiple Drives*, PhD thesis, University of Newcastle.

The verbs of :mod:`seqopt.api` are attributes of the package::

    import seqopt

    model = seqopt.load_model("robinson2016_pouch_1km")
    seqopt.static(model, "full").max_tension_N

They are imported on first use, so that ``import seqopt`` (and the ``seqopt`` command's
start) stays quick. Importing seqopt changes no process-wide setting: the optimiser
limits the BLAS threads for the duration of a solve (:func:`seqopt.api.limit_blas_threads`).
"""

import importlib as _importlib

__version__ = "0.1.0"


def __getattr__(name: str):
    if name.startswith("__") and name != "__all__":
        raise AttributeError(name)
    api = _importlib.import_module("seqopt.api")
    if name == "__all__":
        return api.__all__
    if name in api.__all__:
        return getattr(api, name)
    if name in globals():  # a submodule the import above brought in
        return globals()[name]
    raise AttributeError(f"module 'seqopt' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted({*globals(), *_importlib.import_module("seqopt.api").__all__})
