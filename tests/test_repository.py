"""Repository hygiene: lint, the README's commands, CI, docstrings that match signatures, no work at import."""

import ast
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_is_clean():
    ruff = subprocess.run([sys.executable, "-m", "ruff", "check", str(ROOT)], capture_output=True, encoding="utf-8")
    assert ruff.returncode == 0, ruff.stdout + ruff.stderr


def test_readme_quick_start_has_two_commands_and_ci_runs_the_test_one():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("## Quick start", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    commands = [line.split("#")[0].strip() for line in block.strip().splitlines()]
    assert len(commands) == 2
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    test_cmd = commands[1].replace("python -m", "python3 -m").replace("pip install", "python3 -m pip install -q")
    assert test_cmd.replace('"', "") in ci.replace('"', ""), (test_cmd, ci)
    assert "jumper triple-jump" in commands[0]


def _public_functions():
    import jumper

    pkg = Path(jumper.__file__).parent
    for path in sorted(pkg.rglob("*.py")):
        if path.name == "viewer.py":
            continue
        module = ".".join(path.relative_to(pkg.parent).with_suffix("").parts).replace(".__init__", "")
        mod = __import__(module, fromlist=["_"])
        for name, obj in vars(mod).items():
            if inspect.isfunction(obj) and obj.__module__ == module and not name.startswith("_") and obj.__doc__:
                yield module, name, obj


@pytest.mark.parametrize(("module", "name", "fn"), list(_public_functions()), ids=lambda x: x if isinstance(x, str) else "")
def test_documented_parameters_exist(module, name, fn):
    """Every name listed in a numpy 'Parameters' section is an argument of the function (no drifting docs)."""
    doc = inspect.getdoc(fn)
    if "Parameters\n----------" not in doc:
        return
    section = doc.split("Parameters\n----------", 1)[1]
    section = re.split(r"\n(?:Returns|Raises|Notes|Examples|Attributes)\n-+", section)[0]
    documented = set()
    for line in section.splitlines():
        if line and not line.startswith(" "):
            for part in line.split(":")[0].split(","):
                documented.add(part.strip().lstrip("*"))
    args = set(inspect.signature(fn).parameters)
    assert documented <= args, f"{module}.{name}: documented {sorted(documented - args)} not in {sorted(args)}"


def test_import_does_no_work():
    code = "import sys, jumper; assert 'pinocchio' not in sys.modules and 'scipy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_meshcat_only_in_the_viewer():
    for path in (ROOT / "jumper").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        if "meshcat" in names:
            assert path.name == "viewer.py", path


def test_modules_stay_readable():
    for path in (ROOT / "jumper").rglob("*.py"):
        assert len(path.read_text(encoding="utf-8").splitlines()) <= 420, path


def test_mypy_is_clean():
    """Type-check configuration in pyproject.toml ([tool.mypy]), enforced here."""
    run = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, encoding="utf-8")
    assert run.returncode == 0, run.stdout[-3000:]
