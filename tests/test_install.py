"""An installed copy works on its own: `pip install <repository>` (not editable) into a fresh environment, then
the `robotopia` command from an empty directory — the data it reads at run time is package data, its outputs go
to the current directory, and its child processes find the installed packages, not this source tree.

The fresh environment is a venv without pip whose only extra path is this test environment's site-packages
(for the dependencies and pip itself: nothing is downloaded). Listed through a ``.pth`` line, that directory is
not processed as a site directory, so the editable install of this checkout is not seen there."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

pytestmark = pytest.mark.process

ROOT = Path(__file__).resolve().parent.parent  # the repository


def _site_packages(prefix: Path) -> Path:
    return Path(sysconfig.get_path("purelib", vars={"base": str(prefix), "platbase": str(prefix)}))


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv with the repository pip-installed into it (not editable); returns its bin folder."""
    env_dir = tmp_path_factory.mktemp("fresh") / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    site = _site_packages(env_dir)
    site.mkdir(parents=True, exist_ok=True)
    (site / "dependencies.pth").write_text(str(_site_packages(Path(sys.prefix))) + "\n")
    python = env_dir / "bin" / "python"
    # A copy, so that the build's own folders (build/, *.egg-info) never land in the checkout.
    source = tmp_path_factory.mktemp("source") / "robotopia"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(".git", ".venv*", "runs", "build", "*.egg-info",
                                                                "__pycache__", ".pytest_cache", ".hypothesis"))
    done = subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                           "--disable-pip-version-check", str(source)],
                          capture_output=True, text=True, timeout=300, cwd=env_dir)
    assert done.returncode == 0, done.stderr[-3000:]
    return env_dir / "bin"


def robotopia(bin_dir: Path, cwd: Path, *argv: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run([str(bin_dir / "robotopia"), *argv], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_the_installed_packages_are_used_not_the_checkout(installed, tmp_path):
    done = subprocess.run([str(installed / "python"), "-c",
                           "import agents, robot, scenarios, specs, robotopia; "
                           "print('\\n'.join(m.__file__ for m in (agents, robot, scenarios, specs, robotopia)))"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    venv_dir = installed.parent.resolve()
    for module_file in done.stdout.split():
        assert Path(module_file).resolve().is_relative_to(venv_dir), module_file


def test_version_list_validate_and_roles_from_an_empty_directory(installed, tmp_path):
    version = robotopia(installed, tmp_path, "--version")
    assert version.returncode == 0 and version.stdout.startswith("robotopia "), version

    listed = robotopia(installed, tmp_path, "list")
    assert listed.returncode == 0, listed.stderr
    names = {line.split()[0] for line in listed.stdout.splitlines() if line.strip()}
    assert {"prp", "centralised", "warehouse"} <= names

    shipped = next(_site_packages(installed.parent).glob("specs/nav-prp.xml"))
    valid = robotopia(installed, tmp_path, "validate", str(shipped))
    assert valid.returncode == 0 and "valid organisation 'nav-prp'" in valid.stdout, valid

    own = tmp_path / "mine.xml"
    own.write_text((ROOT / "specs" / "examples" / "moise" / "jacamo_house-building_house-os.xml").read_text())
    assert robotopia(installed, tmp_path, "validate", "mine.xml").returncode == 0
    roles = robotopia(installed, tmp_path, "roles", "mine.xml", "--agents", "3")
    assert roles.returncode == 0, roles.stderr
    assert json.loads(roles.stdout)["assignment"]


def test_run_prp_writes_its_outputs_under_the_current_directory(installed, tmp_path):
    done = robotopia(installed, tmp_path, "run", "prp", "--run-id", "installed-prp", timeout=240)
    out = tmp_path / "runs" / "installed-prp"
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads((out / "report.json").read_text())
    assert report["completed"] is True, report["reason"]
    assert (out / "run.rrd").stat().st_size > 0 and (out / "trajectories.png").stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]  # nothing else written here
