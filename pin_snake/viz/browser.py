"""Headless Chromium: find it, and take a PNG of an exported page."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

from ..errors import RangeError


def find_browser() -> str | None:
    """A headless-capable Chromium on this machine (Debian ``chromium``), or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _command(exe: str, html, out: Path, profile: str, size, at_s: float) -> list[str]:
    """The headless Chromium command line: a fresh profile, no /dev/shm, no network."""
    return [
        exe,
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        f"--user-data-dir={profile}",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--hide-scrollbars",
        "--mute-audio",
        "--no-first-run",
        f"--window-size={int(size[0])},{int(size[1])}",
        "--host-resolver-rules=MAP * ~NOTFOUND",  # nothing may come from the network
        f"--virtual-time-budget={int(1000 * at_s)}",
        f"--screenshot={out}",
        Path(html).resolve().as_uri(),
    ]


def _scratch_dir() -> str:
    """A short scratch folder for Chromium's own (org.chromium.Chromium.*) folders.

    It is removed after the shot, and is not the user's TMPDIR; it is short because Chromium's
    unix sockets in it take 108 bytes at most, so a long TMPDIR falls back to /tmp.
    """
    scratch = tempfile.mkdtemp(prefix="psc-")
    if len(scratch) > 48:
        shutil.rmtree(scratch, ignore_errors=True)
        scratch = tempfile.mkdtemp(prefix="psc-", dir="/tmp")
    return scratch


def _attempt(exe: str, html, out: Path, size, at_s: float, timeout: float) -> str | None:
    """One try of :func:`screenshot`: None if ``out`` was written, else why not."""
    out.unlink(missing_ok=True)
    profile = tempfile.mkdtemp(prefix="pin-snake-chromium-")
    cmd = _command(exe, html, out, profile, size, at_s)
    log = Path(profile) / "stderr.txt"
    scratch = _scratch_dir()
    env = {**os.environ, "TMPDIR": scratch}
    try:
        with open(log, "wb") as err:
            proc = subprocess.Popen(
                cmd, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True, env=env
            )
    except OSError:
        shutil.rmtree(profile, ignore_errors=True)
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    try:
        t0, written = time.monotonic(), None
        while proc.poll() is None and time.monotonic() - t0 < timeout:
            if written is None and out.exists() and out.stat().st_size > 0:
                written = time.monotonic()
            if written is not None and time.monotonic() - written > 2.0:
                break  # written, then hung on the way out
            time.sleep(0.2)
        if out.exists() and out.stat().st_size > 0 and proc.poll() in (None, 0):
            return None
        if proc.poll() is None:
            return f"no screenshot after {timeout:g} s"
        tail = log.read_bytes().decode(errors="replace")[-300:]
        return f"exit {proc.returncode}: {tail}"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        shutil.rmtree(profile, ignore_errors=True)
        shutil.rmtree(scratch, ignore_errors=True)


def screenshot(
    html,
    png,
    at_s: float = 1.0,
    size=(960, 640),
    browser: str | None = None,
    timeout: float = 30.0,
    attempts: int = 3,
) -> Path:
    """Render ``html`` in headless Chromium with the network cut off and save a PNG of it.

    The shot is taken ``at_s`` seconds (virtual time) after loading.

    Each attempt uses a fresh profile directory and no /dev/shm (a container's small /dev/shm
    and a shared profile are the usual causes of a headless Chromium that never returns).  An
    attempt that has written its PNG but not exited two seconds later is stopped and counts;
    one that has written nothing after ``timeout`` seconds is stopped and tried again, up to
    ``attempts`` times.  A shot normally takes 4-9 s here; about one in five hung before.

    Args:
        html: the page (a file written by :func:`~pin_snake.viz.export_html`).
        png: the PNG to write (its folder is made if missing).
        at_s: the virtual time of the shot [s].
        size: the window (width, height) [px].
        browser: the Chromium executable; None: :func:`find_browser`.
        timeout: seconds an attempt may take before it is stopped.
        attempts: how many times to try.

    Returns:
        The PNG's resolved path.

    Raises:
        RangeError: ``at_s`` is not finite and >= 0, no Chromium is found, or every attempt
            failed (the message gives each one's reason).
    """
    if not (math.isfinite(at_s) and at_s >= 0):
        raise RangeError(f"at_s = {at_s!r} s must be finite and >= 0")
    exe = browser or find_browser()
    if exe is None:
        raise RangeError("no Chromium found (Debian: apt-get install chromium)")
    out = Path(png).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    errors = []
    for _ in range(max(1, int(attempts))):
        why = _attempt(exe, html, out, size, at_s, timeout)
        if why is None:
            return out
        errors.append(why)
    raise RangeError(f"Chromium failed {len(errors)} time(s): {'; '.join(errors)}")
