"""The models travel as package data: a built wheel, installed into a fresh venv, loads both.

Marked ``wheel`` (deselect locally with ``-m 'not wheel'``); CI runs it.  The venv reaches the
running environment's site-packages for the heavy dependencies (pin and friends, through a
``.pth`` that calls ``site.addsitedir``, so nested ``.pth`` files such as cmeel's are honoured)
but installs pin-snake itself only from the wheel, and the test checks that the import comes
from the venv.
"""

from __future__ import annotations

import site
import subprocess
import sys
import sysconfig
import textwrap
import venv
from pathlib import Path

import pytest

from .conftest import REPO

pytestmark = pytest.mark.wheel


def test_wheel_installs_and_loads_both_models(tmp_path):
    dist = tmp_path / "dist"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(dist),
            str(REPO),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    wheels = list(dist.glob("pin_snake-*.whl"))
    assert len(wheels) == 1
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(system_site_packages=False, with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    here = [sysconfig.get_paths()["purelib"], *site.getsitepackages()]
    lines = [f"import site; site.addsitedir({d!r})" for d in dict.fromkeys(here)]
    (Path(purelib) / "zz_pin_snake_test_deps.pth").write_text("\n".join(lines) + "\n")
    r = subprocess.run(
        [str(py), "-m", "pip", "install", "--no-deps", "--no-index", str(wheels[0])],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    code = textwrap.dedent(
        """
        import json, math, sys
        import pin_snake as ps
        out = {"file": ps.__file__}
        for name in ("fixed3", "hexapod4"):
            arm = ps.load(name)
            out[name] = [arm.source, len(arm.passive_joints)]
        sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
        out["A"] = sub.pendulum().A
        # reproduce's study scripts ship, so `pin-snake reproduce` runs from the wheel
        from pin_snake.reproduce import SCRIPTS, studies_dir
        out["studies"] = [str(studies_dir() / f"{s}.py") for s in SCRIPTS]
        out["studies_exist"] = all((studies_dir() / f"{s}.py").is_file() for s in SCRIPTS)
        # every module of the source tree must come from the wheel (an editable install on
        # the dependency path would otherwise supply what the wheel lacks)
        import importlib
        out["modules"] = {}
        for name in MODULES:
            mod = importlib.import_module(name)
            out["modules"][name] = getattr(mod, "__file__", "") or ""
        print(json.dumps(out))
        """
    )
    modules = sorted(
        ".".join(p.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
        for p in (REPO / "pin_snake").rglob("*.py")
    )
    code = f"MODULES = {modules!r}\n" + code
    r = subprocess.run(
        [str(py), "-I", "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert r.returncode == 0, r.stdout + r.stderr
    import json

    out = json.loads(r.stdout)
    assert out["file"].startswith(str(env_dir)), out["file"]
    assert out["fixed3"][0].startswith(str(env_dir)) and out["fixed3"][1] == 2
    assert out["hexapod4"][0].startswith(str(env_dir)) and out["hexapod4"][1] == 3
    assert abs(out["A"] - 32.8) < 1e-6
    assert out["studies_exist"] and all(f.startswith(str(env_dir)) for f in out["studies"])
    assert len(out["modules"]) == len(modules) > 20
    stray = {k: v for k, v in out["modules"].items() if not v.startswith(str(env_dir))}
    assert not stray, f"modules not from the wheel: {stray}"
