"""Fresh virtual environments for install tests, isolated from the base interpreter.

A venv made with ``--system-site-packages`` sees the *base* interpreter's packages,
so a test run in it passes only where those happen to be installed (it did, once, on
a machine whose base Python had numba). :func:`venv_beside_this_one` instead makes a
venv that sees exactly the packages of the environment running the tests.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

__all__ = ["run", "venv_beside_this_one"]

_PURELIB = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
_BASE_SITE = (
    "import site, sys; base = site.getsitepackages([sys.base_prefix]); "
    "print([p for p in sys.path if p in base])"
)


def run(
    args: list[str | Path], cwd: Path, *, check: bool = True
) -> subprocess.CompletedProcess[str]:
    """Run ``args`` without ``PYTHON*``/``VIRTUAL_ENV`` variables; assert success if ``check``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    proc = subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    if check:
        assert proc.returncode == 0, f"{args} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def venv_beside_this_one(venv: Path) -> Path:
    """A venv whose packages are this environment's (and what is installed into it
    later, which comes first); returns its python."""
    # No pip or setuptools of its own: this environment's are used (the old bundled
    # setuptools would otherwise shadow them).
    run([sys.executable, "-m", "venv", "--without-pip", venv], venv.parent)
    python = venv / "bin" / "python"
    purelib = Path(run([python, "-c", _PURELIB], venv.parent).stdout.strip())
    ours = dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])
    # addsitedir (not a bare path line) so that this environment's .pth files, the
    # editable gridpilot's included, are processed too.
    lines = [f"import site; site.addsitedir({path!r})" for path in ours]
    (purelib / "_gridpilot_test_parent.pth").write_text("\n".join(lines) + "\n")
    base = run([python, "-c", _BASE_SITE], venv.parent).stdout.strip()
    assert base == "[]", f"the test venv sees the base interpreter's site-packages: {base}"
    return python
