"""The application of Ch. 2: the wing-box bay as data, its fasteners, clearance, and reach.

``bay``: :class:`BaySpec` (a spec file, the parts as coal-usable primitives) and
:func:`default_bay`; ``fasteners``: the rows of the three joint types of 2.1;
``collision``: :class:`Clearance`, the arm's and the bay's collision geometry in one
Pinocchio ``GeometryModel``, the minimum clearance at a configuration, along a run and through
the porthole; ``reach``: configurations that put the ``tool`` frame at a fastener along its
approach; ``coverage``: every fastener reached or why not, and its independent check;
``design``: brakes and drive for a payload (2.2, Ch. 6).
"""

from .bay import DEFAULT_BAY_PATH, BaySpec, Part, default_bay
from .collision import Clearance, ClearanceReport, ClearanceTrace, PortholePass, bay_for
from .coverage import CoverageReport, FastenerReach, VerifyReport, coverage, verify
from .design import DesignReport, Proposal, check_design, propose_design
from .fasteners import JOINT_TYPES, Fastener, fasteners, load_fasteners
from .reach import Porthole, ReachResult, reach, reach_all

__all__ = [
    "BaySpec",
    "Part",
    "default_bay",
    "DEFAULT_BAY_PATH",
    "Fastener",
    "fasteners",
    "load_fasteners",
    "JOINT_TYPES",
    "Clearance",
    "ClearanceReport",
    "ClearanceTrace",
    "PortholePass",
    "bay_for",
    "Porthole",
    "ReachResult",
    "reach",
    "reach_all",
    "coverage",
    "verify",
    "CoverageReport",
    "FastenerReach",
    "VerifyReport",
    "DesignReport",
    "Proposal",
    "check_design",
    "propose_design",
]
