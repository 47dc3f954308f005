"""Embedded arm models: generated URDFs and the parameter files they are generated from.

Installed as the package ``pin_snake.urdf`` (see ``pyproject.toml``), so the models are found
through :mod:`importlib.resources` from a wheel and from an editable checkout alike.
Regenerate with ``python scripts/generate_models.py``; never edit the ``.urdf`` files by hand.
"""
