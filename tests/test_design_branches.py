"""No code outside ``evaluation/designs/`` branches on a study design's key (issue 30): it asks
the design object (``experiment.design_kind``, :data:`evaluation.designs.DESIGNS`) instead.

A branch is, in Python, a comparison with a design key (``design == "acr"``, ``design in
("pairwise", ...)``), a dictionary keyed by design keys (a dispatch table), ``shows_pairs`` or
an ``Experiment.Design.MUSHRA``-style member; in a template or a page script, ``shows_pairs``, a
``design ==``/``!=`` test or a design key quoted in a ``{% if %}``. Mentions are allowed (a
migration's choices, a docstring, an error message); tests and migrations are not scanned.
"""

import ast
import re
from pathlib import Path

from evaluation.designs import DESIGNS

ROOT = Path(__file__).parents[1]
SCANNED = ("evaluation", "stimuli", "renderer", "synthesis", "config", "scripts", "bench",
           "templates", "static")  # fmt: skip
KEYS = frozenset(DESIGNS)
MEMBERS = frozenset(key.upper() for key in KEYS)
TEMPLATE_BRANCH = re.compile(
    r"shows_pairs|design\s*(==|!=)|\{%\s*(el)?if[^%]*[\"'](" + "|".join(KEYS) + r")[\"']"
)


def _outside_designs(path: Path, root: Path) -> bool:
    parts = path.relative_to(root).parts
    return parts[:2] != ("evaluation", "designs") and "migrations" not in parts


def _is_key(node) -> bool:
    if isinstance(node, ast.Constant):
        return node.value in KEYS
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return any(_is_key(element) for element in node.elts)
    return isinstance(node, ast.Attribute) and node.attr in MEMBERS


def python_branches(source: str) -> list[int]:
    """The line numbers of ``source``'s branches on a design key."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare) and any(map(_is_key, [node.left, *node.comparators])):
            found.append(node.lineno)
        elif isinstance(node, ast.Dict) and any(
            key is not None and _is_key(key) for key in node.keys
        ):
            found.append(node.lineno)
        elif isinstance(node, ast.Attribute) and (
            node.attr == "shows_pairs" or (node.attr in MEMBERS and _named_design(node.value))
        ):
            found.append(node.lineno)
    return found


def _named_design(node) -> bool:
    return isinstance(node, ast.Attribute | ast.Name) and "Design" in ast.unparse(node)


def text_branches(text: str) -> list[int]:
    """The line numbers of a template's or a script's branches on a design key."""
    return [n for n, line in enumerate(text.splitlines(), 1) if TEMPLATE_BRANCH.search(line)]


def branches(root: Path = ROOT) -> list[str]:
    found = []
    for folder in SCANNED:
        for path in sorted((root / folder).rglob("*")) if (root / folder).is_dir() else []:
            if (
                not path.is_file()
                or not _outside_designs(path, root)
                or "node_modules" in path.parts
            ):
                continue
            if path.suffix == ".py":
                lines = python_branches(path.read_text(encoding="utf-8"))
            elif path.suffix in (".html", ".js"):
                lines = text_branches(path.read_text(encoding="utf-8"))
            else:
                continue
            found += [f"{path.relative_to(root)}:{line}" for line in lines]
    return found


def test_no_code_outside_the_designs_branches_on_a_design_key():
    assert branches() == []


def test_it_finds_the_branches_there_were_before_the_registry(tmp_path):
    """The code of before the registry (its survey views and downloads, as they were) fails."""
    (tmp_path / "evaluation").mkdir()
    (tmp_path / "evaluation" / "old.py").write_text(
        "def formats(experiment):\n"
        "    if experiment.shows_pairs:\n"
        "        return PAIRS\n"
        "    return {Experiment.Design.MUSHRA: ('csv', 'mushra')}[experiment.design]\n"
    )
    assert branches(tmp_path) == [
        "evaluation/old.py:2",
        "evaluation/old.py:4",
        "evaluation/old.py:4",
    ]


def test_it_finds_each_kind_of_branch():
    source = (
        'if experiment.design == "acr": pass\n'
        'ok = design in ("pairwise", "appropriateness")\n'
        'TABLE = {"mushra": 1}\n'
        "x = experiment.shows_pairs\n"
        "y = Experiment.Design.MUSHRA\n"
        '"""A docstring may say mushra, and "acr" too."""\n'
        'z = f(design="acr")\n'
    )
    assert python_branches(source) == [1, 2, 3, 4, 5]
    template = (
        '{% if results.design == "acr" %}x{% endif %}\n'
        "{% if experiment.shows_pairs %}y{% endif %}\n"
        '{% elif d == "pairwise" %}\n'
        "<p>MUSHRA-style pairwise pages</p>\n"
    )
    assert text_branches(template) == [1, 2, 3]
