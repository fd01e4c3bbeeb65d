"""The architecture holds: import-linter's contract, and docs/architecture.md names every module.

**The contract** (pyproject.toml, [tool.importlinter]) is checked with import-linter on the real
tree; each way of breaking it is tried on a copy of the tree with one extra module, so the real
packages are never touched.

**The page.** Every Python module of the packages (``__init__.py`` and ``migrations/`` aside) is
named in the tree of the page's "The parts" section, the tree names no ``.py`` file that does not
exist, every module has a docstring, and every dotted name (``evaluation.clips.store``) and path
the page mentions exists. The tree is read by one rule:

- A line whose indentation reaches the description column of the entry above it (where that
  entry's text starts after its name) continues that entry. Any other line is an entry, and its
  first word is a folder (``clips/``, ``management/commands/``) or a module (``paths.py``).
- An entry's folder is the nearest less indented folder entry above it, and a folder entry's own
  lines belong to that folder: ``clips/`` under ``evaluation/`` is ``evaluation/clips/``.
- Every ``*.py`` word in a folder's lines (its entry and continuation lines, or a module entry's)
  names that file in that folder: ``store.py`` on the lines of ``clips/`` names
  ``evaluation/clips/store.py``, whether it heads a line or sits in the text.
- A command module (``management/commands/report.py``) is named when its command's name
  (``report``) appears as a word in its folder's lines.
"""

import ast
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PACKAGES = ("synthesis", "renderer", "stimuli", "evaluation", "config")
PAGE = ROOT / "docs" / "architecture.md"
MODULE_WORD = re.compile(r"(?<![\w./-])((?:\w+/)*\w+\.py)\b")
DOTTED_NAME = re.compile(rf"\b((?:{'|'.join(PACKAGES)})(?:\.\w+)+)")
CODE_PATH = re.compile(r"`((?:[\w.-]+/)+[\w-]+\.\w+)`")  # `docs/x.md`, not `format/1`
LINK = re.compile(r"\]\(([^)#\s]+)")


def lint_imports(cwd: Path) -> subprocess.CompletedProcess:
    command = [str(Path(sys.executable).with_name("lint-imports")), "--no-cache"]
    wide = os.environ | {"COLUMNS": "200"}  # one line per contract, however long its name
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, env=wide)


def test_the_project_keeps_its_architecture_contract():
    result = lint_imports(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


@pytest.mark.parametrize(
    ("module", "source", "contract"),
    [
        ("renderer/_probe.py", "import django\n", "never import Django"),
        ("synthesis/motion/_probe.py", "import config.settings\n", "never import Django"),
        ("synthesis/_probe.py", "import renderer.video\n", "Layers: config"),
        ("stimuli/_probe.py", "import django.db\n", "never import Django"),
        ("renderer/_probe.py", "import stimuli.manifest\n", "Layers: config"),
        ("synthesis/words/_probe.py", "import synthesis.learning.features\n", "synthesis layers"),
        ("synthesis/motion/_probe.py", "import synthesis.words.timing\n", "synthesis layers"),
        ("synthesis/learning/_probe.py", "import synthesis.cli\n", "synthesis layers"),
        ("synthesis/words/_probe.py", "import synthesis.words.tts\n", "No import cycles"),
        ("evaluation/analysis/_probe.py", "import django.db\n", "runs without Django"),
        ("evaluation/analysis/_probe.py", "import evaluation.models\n", "runs without Django"),
        ("evaluation/survey/_probe.py", "import evaluation.admin\n", "survey never imports"),
        ("evaluation/survey/_probe.py", "import evaluation.clips.store\n", "survey never imports"),
    ],
)
def test_breaking_the_contract_fails_the_check(tmp_path, module, source, contract):
    for package in PACKAGES:
        shutil.copytree(ROOT / package, tmp_path / package, ignore=shutil.ignore_patterns("*.pyc"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    (tmp_path / module).write_text(source)
    if "cycles" in contract:  # tts must import the probe back to close the cycle
        tts = tmp_path / "synthesis/words/tts.py"
        tts.write_text(tts.read_text() + "\nfrom synthesis.words import _probe  # noqa\n")

    result = lint_imports(tmp_path)

    assert result.returncode != 0
    broken = [line for line in result.stdout.splitlines() if line.endswith("BROKEN")]
    assert any(contract in line for line in broken), result.stdout


# The page and the modules.


def modules() -> list[Path]:
    """Every module of the packages, relative to the repository: no ``__init__.py``, no migration."""
    found = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            relative = path.relative_to(ROOT)
            if path.name != "__init__.py" and "migrations" not in relative.parts:
                found.append(relative)
    return found


def parts_tree(text: str) -> list[str]:
    """The lines of the first code block of the page's "The parts" section."""
    section = text.split("\n## The parts\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```")[1]
    return block.split("\n", 1)[1].splitlines()  # without the fence's own line


def folder_lines(tree: list[str]) -> dict[tuple[str, ...], list[str]]:
    """The tree's lines grouped by the folder they belong to (the module docstring's rule)."""
    by_folder: dict[tuple[str, ...], list[str]] = {}
    folders: list[tuple[int, tuple[str, ...]]] = []  # (indentation, folder) of the open entries
    description_column = sys.maxsize  # no entry above the first line
    folder: tuple[str, ...] = ()
    for line in tree:
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        if indent < description_column:  # an entry
            name = line.split()[0]
            assert name.endswith(("/", ".py")), f"a tree entry names no folder or module: {line!r}"
            while folders and folders[-1][0] >= indent:
                folders.pop()
            folder = folders[-1][1] if folders else ()
            if name.endswith("/"):
                folder += tuple(name.strip("/").split("/"))
                folders.append((indent, folder))
            text = line[indent + len(name) :]
            description_column = indent + len(name) + len(text) - len(text.lstrip())
            if not text.strip():
                description_column = indent + len(name) + 1
        by_folder.setdefault(folder, []).append(line)
    return by_folder


def named_in(tree: list[str]) -> tuple[set[Path], set[Path]]:
    """The modules the tree names, and the command modules whose command it names."""
    named, commands = set(), set()
    for folder, lines in folder_lines(tree).items():
        text = "\n".join(lines)
        for word in MODULE_WORD.findall(text):
            named.add(Path(*folder, word))
        if folder[-2:] == ("management", "commands"):
            for path in (ROOT / Path(*folder)).glob("*.py"):
                if re.search(rf"\b{path.stem}\b", text):
                    commands.add(path.relative_to(ROOT))
    return named, commands


def test_the_page_names_every_module():
    named, commands = named_in(parts_tree(PAGE.read_text()))

    missing = [str(path) for path in modules() if path not in named | commands]

    assert not missing, f"docs/architecture.md, The parts, does not name: {', '.join(missing)}"


def test_the_page_names_no_module_that_does_not_exist():
    named, _ = named_in(parts_tree(PAGE.read_text()))

    stale = sorted(str(path) for path in named if not (ROOT / path).is_file())

    assert not stale, f"docs/architecture.md, The parts, names missing files: {', '.join(stale)}"


def test_every_module_has_a_docstring():
    without = [str(path) for path in modules() if not ast.get_docstring(ast.parse(path_text(path)))]

    assert not without, f"modules without a docstring: {', '.join(without)}"


def path_text(path: Path) -> str:
    return (ROOT / path).read_text()


def top_level_names(body: list[ast.stmt]) -> set[str]:
    """The names a module's (or class's) body binds, through ``if`` and ``try`` blocks."""
    names = set()
    for node in body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                names |= {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names |= {(alias.asname or alias.name).split(".")[0] for alias in node.names}
        elif isinstance(node, ast.If | ast.Try):
            blocks = [node.body, node.orelse, getattr(node, "finalbody", [])]
            blocks += [handler.body for handler in getattr(node, "handlers", [])]
            for block in blocks:
                names |= top_level_names(block)
    return names


def resolves(dotted: str) -> bool:
    """Whether ``dotted`` is a module of the tree, or a name (or a class's member) defined in one."""
    parts = dotted.split(".")
    for end in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:end])
        if base.with_suffix(".py").is_file():
            source = base.with_suffix(".py")
        elif (base / "__init__.py").is_file():
            source = base / "__init__.py"
        elif base.is_dir():
            return end == len(parts)
        else:
            continue
        rest = parts[end:]
        if not rest:
            return True
        body = ast.parse(source.read_text()).body
        if rest[0] not in top_level_names(body):
            return False
        classes = [n for n in body if isinstance(n, ast.ClassDef) and n.name == rest[0]]
        return len(rest) == 1 or not classes or rest[1] in top_level_names(classes[0].body)
    return False


def test_every_dotted_name_on_the_page_exists():
    names = sorted(set(DOTTED_NAME.findall(PAGE.read_text())))

    unknown = [name for name in names if not resolves(name)]

    assert names and not unknown, f"docs/architecture.md names what does not exist: {unknown}"


def test_every_path_on_the_page_exists():
    text = PAGE.read_text()
    paths = [ROOT / path for path in CODE_PATH.findall(text)]
    paths += [PAGE.parent / link for link in LINK.findall(text) if "://" not in link]

    missing = sorted(str(path.relative_to(ROOT)) for path in paths if not path.exists())

    assert not missing, f"docs/architecture.md names missing paths: {missing}"


def test_the_tree_rule_reads_folders_continuations_and_commands():
    tree = [
        "evaluation/           the app",
        "  clips/                store.py (stores), rules.py",
        "                        tables.py (the one reader)",
        "  viewing.py            the rule; see clips/",
        "  management/commands/  report, import_experiment",
        "renderer/             padding.py",
    ]

    named, commands = named_in(tree)

    assert named == {
        Path("evaluation/clips/store.py"),
        Path("evaluation/clips/rules.py"),
        Path("evaluation/clips/tables.py"),
        Path("evaluation/viewing.py"),
        Path("renderer/padding.py"),
    }
    assert Path("evaluation/management/commands/report.py") in commands
    assert Path("evaluation/management/commands/export_ratings.py") not in commands
