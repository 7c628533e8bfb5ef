"""The house rules, read from the source: no import cycle, no `kind` branch outside the forms,
every command-line option declared once, every module documented."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "cstab"
FORMS = {"form.py", "table.py", "lazy.py", "plan.py", "computation.py"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Every cstab module `name` imports, at module level or inside functions."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:  # `from . import x` may name a module
                if f"{target}.{alias.name}" in known:
                    found.add(f"{target}.{alias.name}")
                elif target in known:
                    found.add(target)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name in known}
    found.discard(name)
    return found


def test_no_import_cycle_among_cstab_modules_at_module_level_or_inside_functions():
    modules = _modules()
    graph = {m: _imports(m, p, set(modules)) for m, p in modules.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(trail[trail.index(nxt):] + [nxt] if nxt in trail else [node, nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_branch_on_a_forms_kind_outside_the_form_classes():
    pattern = re.compile(r"getattr\([^)]*['\"]kind['\"]|\b(?:table|form|t|plan|c)\.kind\s*(?:==|!=|in\b)"
                         r"|\[['\"]kind['\"]\]\s*(?:==|!=)")
    offenders = []
    for name, path in _modules().items():
        if path.name in FORMS:
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(ROOT.parent)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_every_command_line_option_is_declared_once():
    declared: dict[str, list[str]] = {}
    for path in sorted((ROOT / "cli").glob("*.py")):
        for match in re.finditer(r"click\.option\(\s*(?:\"-\w\",\s*)?\"(--[\w-]+)\"", path.read_text()):
            declared.setdefault(match.group(1), []).append(path.name)
    assert declared, "no options found: the pattern no longer matches the source"
    assert {"--tolerance", "--max-error", "--resolution", "--interp", "--real", "--force"} <= set(declared)
    twice = {option: files for option, files in declared.items() if len(files) > 1}
    assert not twice, f"declared more than once: {twice}"
    outside = [p.name for p in ROOT.rglob("*.py") if p.parent != ROOT / "cli" and "click.option(" in p.read_text()]
    assert not outside, f"options declared outside cstab/cli: {outside}"


def test_every_module_opens_with_a_docstring():
    missing = [str(p.relative_to(ROOT.parent)) for p in ROOT.rglob("*.py")
               if p.name != "__main__.py" and ast.get_docstring(ast.parse(p.read_text())) is None]
    assert not missing, missing
