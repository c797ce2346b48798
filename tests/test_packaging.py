"""The wheel carries every module: build it, install it in a fresh venv, import everything.

A subpackage missing from pyproject's package list would pass every other test (they run on
the editable install) and break every user: this test is what catches it. It also checks that
nothing is installed as top-level `datasets`, `trackers` or `harness`, which would shadow the
PyPI packages of those names.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds a wheel and a venv: about 3 s

ROOT = Path(__file__).resolve().parents[1]
CODE_FOLDERS = {"harness": "roadtrack.harness", "trackers": "roadtrack.trackers",
                "datasets": "roadtrack.datasets"}


def _source_modules() -> list[str]:
    modules = []
    for folder, package in CODE_FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules.append(".".join([package, *parts]))
    return modules


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """Built from a clean copy of the tree: a stale build/ folder must not fill the gaps."""
    out = tmp_path_factory.mktemp("dist")
    source = tmp_path_factory.mktemp("src") / "roadtrack"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "dist", "*.egg-info", "__pycache__", "results", ".*cache"))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "--wheel-dir", str(out), str(source)],
        check=True, cwd=source, capture_output=True, text=True,
    )
    (wheel,) = out.glob("roadtrack-*.whl")
    return wheel


def test_wheel_holds_only_the_roadtrack_namespace(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == {"roadtrack"}
    for module in _source_modules():
        parts = module.split(".")
        as_file = "/".join(parts) + ".py"
        as_pkg = "/".join(parts) + "/__init__.py"
        assert as_file in names or as_pkg in names, f"{module} is missing from the wheel"
    # the demo's config ships with the command that reads it; scripts for other venvs do not
    assert "roadtrack/harness/cli/demo.yaml" in names
    assert not [n for n in names if n.endswith("peers.py")]


def test_harness_top_level_is_only_subpackages() -> None:
    """The tree shows the flow: no flat modules beside the subpackages, each one documented."""
    harness = ROOT / "harness"
    assert sorted(p.name for p in harness.glob("*.py")) == ["__init__.py"]
    for package in sorted(p.parent for p in harness.rglob("__init__.py")):
        text = (package / "__init__.py").read_text()
        assert text.startswith('"""') and len(text.split("\n")[0]) > 10, package


def test_fresh_venv_imports_every_module_from_the_wheel(wheel: Path, tmp_path: Path) -> None:
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q",
         str(wheel)],
        check=True, capture_output=True, text=True,
    )
    # Dependencies (numpy, torch, ...) come from the dev venv, appended *after* the fresh
    # site-packages; .pth files there are not run, so its editable roadtrack stays inactive.
    site = Path(subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True).stdout.strip())
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    modules = _source_modules()
    script = (
        "import importlib, sys\n"
        f"site = {str(site)!r}\n"
        f"for name in {modules!r}:\n"
        "    module = importlib.import_module(name)\n"
        "    assert module.__file__.startswith(site), (name, module.__file__)\n"
        "print(len(sys.modules))\n"
    )
    result = subprocess.run([str(python), "-c", script], capture_output=True, text=True,
                            cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    cli = subprocess.run([str(env_dir / "bin" / "harness"), "--help"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert cli.returncode == 0 and "score" in cli.stdout, cli.stderr
