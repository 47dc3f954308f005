"""Sweeps on Dask (issue 14): many independent simulations or plans.

They run serially or on a ``dask.distributed`` cluster, reproducible from one seed and saved
resumably to parquet.

Needs the ``sweeps`` extra (``pip install pin-snake[sweeps]``: dask[distributed], pyarrow);
the serial path without a store needs neither.

    from pin_snake.sweeps import robustness, run_sweep
    res, table = robustness(50, seed=0, scheduler="local", n_workers=2, store="out/rob")
"""

from . import core, studies, tasks
from .core import *  # noqa: F403  (each module's names, one list: its __all__)
from .studies import *  # noqa: F403
from .tasks import *  # noqa: F403

#: one list: each module's own
__all__ = [*core.__all__, *tasks.__all__, *studies.__all__]
