"""Sweeps on Dask (issue 14): many independent simulations or plans.

They run serially or on a ``dask.distributed`` cluster, reproducible from one seed and saved
resumably to parquet.

Needs the ``sweeps`` extra (``pip install pin-snake[sweeps]``: dask[distributed], pyarrow);
the serial path without a store needs neither.

    from pin_snake.sweeps import robustness, run_sweep
    res, table = robustness(50, seed=0, scheduler="local", n_workers=2, store="out/rob")
"""

from .core import SweepResult, check_scheduler, read_store, run_sweep, task_seeds
from .studies import (
    ERROR_LEVELS,
    TOLERANCES_DEG,
    binomial_interval,
    convergence,
    convergence_tasks,
    roa,
    roa_tasks,
    robustness,
    robustness_markdown,
    robustness_table,
    robustness_tasks,
)
from .tasks import (
    CONVERGENCE_PLANNERS,
    STRATEGIES,
    ConvergenceTask,
    RoaTask,
    RobustnessTask,
    convergence_plan,
    run_convergence,
    run_roa,
    run_robustness,
    succeeded,
)

__all__ = [
    "SweepResult",
    "run_sweep",
    "task_seeds",
    "check_scheduler",
    "read_store",
    "ERROR_LEVELS",
    "TOLERANCES_DEG",
    "STRATEGIES",
    "CONVERGENCE_PLANNERS",
    "RobustnessTask",
    "ConvergenceTask",
    "RoaTask",
    "run_robustness",
    "run_convergence",
    "run_roa",
    "convergence_plan",
    "succeeded",
    "robustness_tasks",
    "convergence_tasks",
    "roa_tasks",
    "robustness",
    "convergence",
    "roa",
    "binomial_interval",
    "robustness_table",
    "robustness_markdown",
]
