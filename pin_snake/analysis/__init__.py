"""Analyses of Ch. 3.3 and Ch. 5 on the exact model (controllability; Lyapunov in later work)."""

from .controllability import (
    BracketReport,
    concurrent_input_matrix,
    concurrent_rank,
    concurrent_singular_set,
    lie_bracket_report,
    linear_controllability,
    singular_free_angles,
)

__all__ = [
    "BracketReport",
    "concurrent_input_matrix",
    "concurrent_rank",
    "concurrent_singular_set",
    "lie_bracket_report",
    "linear_controllability",
    "singular_free_angles",
]
