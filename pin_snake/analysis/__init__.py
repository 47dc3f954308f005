"""Analyses of Ch. 3.3 (controllability) and Ch. 5 (Lyapunov function, regions of attraction)."""

from .controllability import (
    BracketReport,
    concurrent_input_matrix,
    concurrent_rank,
    concurrent_singular_set,
    lie_bracket_report,
    linear_controllability,
    singular_free_angles,
)
from .lyapunov import ClosedLoop, appendix_c, appendix_e_level, verify_vdot
from .regions import RegionEstimate, region_of_attraction, simulate_closed_loop

__all__ = [
    "BracketReport",
    "ClosedLoop",
    "RegionEstimate",
    "appendix_c",
    "appendix_e_level",
    "concurrent_input_matrix",
    "concurrent_rank",
    "concurrent_singular_set",
    "lie_bracket_report",
    "linear_controllability",
    "region_of_attraction",
    "simulate_closed_loop",
    "singular_free_angles",
    "verify_vdot",
]
