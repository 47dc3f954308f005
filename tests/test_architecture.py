"""The layers of DESIGN.md section 4 (as corrected in the README): a module imports only from
lower layers, or from its own subpackage.  Read with ast, so nothing is imported."""

from __future__ import annotations

import ast

from .conftest import REPO

#: rank of each top-level module or subpackage of pin_snake (lower imports nothing higher)
LAYERS = {
    "errors": 0,
    "_json": 0,
    "_record": 0,
    "_checks": 0.5,  # argument checks: above errors, below everything that checks arguments
    "integrate": 0,  # the RK4 kernels, the Hermite interpolant, event location (numpy, scipy)
    "_kernels": 0,  # the compiled (numba) one-link shoots and Newton: numpy and numba only
    "models": 1,
    "approximate": 1,
    "trajectory": 1,
    "model": 2,
    "generator": 2,  # the old address of models, re-exported
    "plants": 3,  # one Plant interface on every model: below everything that plans or runs
    "reports": 4,
    "dynamics": 5,  # the old address of reports, re-exported
    "kinematics": 4,
    "mjcf": 4,  # MJCF export: needs only the model
    "appendix_a": 4,
    "calibration": 4,
    "analysis": 4,
    "planning": 4,
    "control": 5,
    "task": 5.5,  # the application of Ch. 2: bay, fasteners, clearance (coal), reach, design
    "sim": 5,
    "simulate": 6,  # the old address of sim, re-exported
    "deploy": 5.25,  # the deployment moves on the simulator: below task (the tour runs them)
    "sweeps": 6,  # runs planners, controllers and the simulator over many tasks (on Dask)
    "viz": 6,
    "visualize": 7,  # the old address of viz, re-exported
    "comparisons": 6,  # the thesis's numbers as a table (imports nothing of pin_snake)
    "demo": 7,
    "reproduce": 7,
    "cli": 8,
    "studies": 8,  # the scripts behind reproduce: they may use all of pin_snake
}


def _unit(path) -> str:
    rel = path.relative_to(REPO / "pin_snake")
    return rel.parts[0].removesuffix(".py")


def _imports(path):
    tree = ast.parse(path.read_text())
    unit = _unit(path)
    pkg_depth = len(path.relative_to(REPO / "pin_snake").parts) - 1
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against pin_snake
                up = node.level - 1
                if up > pkg_depth:
                    continue
                base = list(path.relative_to(REPO / "pin_snake").parts[: pkg_depth - up])
                target = base + (node.module.split(".") if node.module else [])
                if not target:  # "from . import x" at the top: x is the unit
                    for alias in node.names:
                        yield unit, alias.name, node.lineno
                    continue
                yield unit, target[0].removesuffix(".py"), node.lineno
            elif node.module and node.module.startswith("pin_snake."):
                yield unit, node.module.split(".")[1], node.lineno


def test_no_module_imports_a_higher_layer():
    bad = []
    for path in sorted((REPO / "pin_snake").rglob("*.py")):
        if path.name == "__init__.py" and path.parent == REPO / "pin_snake":
            continue  # the package's public face re-exports every layer
        for unit, target, line in _imports(path):
            if target == unit or target not in LAYERS:
                continue
            if LAYERS[target] >= LAYERS[unit]:
                bad.append(
                    f"{path.relative_to(REPO)}:{line}: {unit} (layer {LAYERS[unit]}) "
                    f"imports {target} (layer {LAYERS[target]})"
                )
    assert not bad, "\n".join(bad)


def test_every_module_has_a_layer():
    units = {
        _unit(p)
        for p in (REPO / "pin_snake").rglob("*.py")
        if p.name != "__init__.py" or p.parent != REPO / "pin_snake"
    }
    assert units <= set(LAYERS), units - set(LAYERS)


def test_the_import_reader_sees_known_imports():
    """Guards against a vacuous check: known edges are found."""
    edges = {(u, t) for p in (REPO / "pin_snake").rglob("*.py") for u, t, _ in _imports(p)}
    assert ("model", "approximate") in edges
    assert ("sim", "model") in edges
    assert ("planning", "trajectory") in edges
    assert ("planning", "plants") in edges and ("control", "plants") in edges
    assert ("cli", "sim") in edges


def test_top_level_names_the_readme_uses():
    """What the README and DESIGN §5 use is importable from ``pin_snake`` itself (review §3.1:
    ``simulate_sequence``, ``Move``, ``BrakeEvent``, ``IntermittentController``, ``AxisPlan``
    and ``sigmoid_reference`` were only in subpackages)."""
    import pin_snake as ps

    for name in (
        "load",
        "ModulatedPendulum",
        "plan_sigmoid",
        "plan_axis",
        "AxisPlan",
        "simulate",
        "simulate_sequence",
        "Move",
        "BrakeEvent",
        "Effects",
        "LyapunovController",
        "IntermittentController",
        "sigmoid_reference",
    ):
        assert name in ps.__all__ and getattr(ps, name) is not None, name
    assert ps.simulate_sequence is __import__("pin_snake.sim", fromlist=["x"]).simulate_sequence
    assert sorted(set(ps.__all__)) == sorted(ps.__all__)  # no name twice


def test_no_pyplot_or_backend_switch_in_the_package():
    """Library code draws on Figure objects: ``matplotlib.use()`` or pyplot would change the
    backend of a user's session (the studies ship in the package since issue 13)."""
    bad = [
        f"{p.relative_to(REPO)}:{i}"
        for p in (REPO / "pin_snake").rglob("*.py")
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if line.strip().startswith(("matplotlib.use(", "import matplotlib.pyplot"))
        or "from matplotlib import pyplot" in line
    ]
    assert not bad, bad


#: the size limits of issue 13: a module a maintainer can read, a function that fits a screen
MODULE_MAX_LINES = 600
FUNCTION_MAX_LINES = 80


def _code_lines(node) -> int:
    """Lines of a function without its docstring (documentation is not counted against it)."""
    n = node.end_lineno - node.lineno + 1
    first = node.body[0] if node.body else None
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        n -= first.end_lineno - first.lineno + 1
    return n


def test_no_module_over_600_lines_and_no_function_over_80():
    big, long = [], []
    for path in sorted((REPO / "pin_snake").rglob("*.py")):
        text = path.read_text()
        rel = path.relative_to(REPO)
        if text.count("\n") > MODULE_MAX_LINES:
            big.append(f"{rel}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if _code_lines(node) > FUNCTION_MAX_LINES:
                    long.append(f"{rel}:{node.lineno} {node.name}: {_code_lines(node)} lines")
    assert not big and not long, "\n".join(big + long)


def test_the_size_rule_counts_code_not_docstrings():
    """Guards against a vacuous check: a long body counts, a long docstring does not."""
    long_body = ast.parse("def f():\n" + "    x = 1\n" * 90).body[0]
    long_doc = ast.parse('def g():\n    """' + "d\n" * 90 + '"""\n    return 1\n').body[0]
    assert _code_lines(long_body) == 91 and _code_lines(long_doc) == 2
