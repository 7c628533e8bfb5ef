"""The house rules, read from the source: no import cycle, no `kind` branch outside the forms,
every command-line option declared once, every module documented."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "cstab"
FORMS = {"forms/base.py", "forms/grid/table.py", "forms/grid/lazy.py", "forms/plan/plan.py", "forms/computed/computation.py"}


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
        if path.relative_to(ROOT).as_posix() in FORMS:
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


# --- the layout: a folder is a concept -------------------------------------------------------
ASIDE = {"__init__.py", "__main__.py", "templates", "__pycache__"}
FAMILIES = {"grid": ("table.py", "build.py", "c.py"), "plan": ("plan.py", "compile.py", "c.py"),
            "computed": ("computation.py", "compile.py", "c.py")}  # class, compiler, C emitter


def test_the_package_top_level_holds_at_most_twelve_entries():
    entries = sorted(p.name for p in ROOT.iterdir() if p.name not in ASIDE and not p.name.startswith("."))
    assert len(entries) <= 12, entries


def test_no_folder_holds_more_than_twelve_modules():
    crowded = {}
    for folder in [ROOT, *(p for p in ROOT.rglob("*") if p.is_dir() and p.name != "__pycache__")]:
        modules = [p.name for p in folder.glob("*.py") if p.name not in ASIDE]
        if len(modules) > 12:
            crowded[str(folder.relative_to(ROOT.parent))] = len(modules)
    assert not crowded, crowded


def test_no_two_modules_in_one_folder_are_variants_of_one_word():
    def stem(name: str) -> str:  # compute/computation, reduce/reduction, report/report_format
        word = name.split("_")[0]
        for suffix in ("ation", "ition", "tion", "ing", "ion", "e", "s"):
            if word.endswith(suffix) and len(word) - len(suffix) >= 4:
                return word[: -len(suffix)]
        return word

    clashes = []
    for folder in [ROOT, *(p for p in ROOT.rglob("*") if p.is_dir() and p.name != "__pycache__")]:
        seen: dict[str, str] = {}
        for p in sorted(folder.glob("*.py")):
            if p.name in ASIDE:
                continue
            key = stem(p.stem)
            if key in seen:
                clashes.append(f"{folder.relative_to(ROOT.parent)}: {seen[key]} ~ {p.name}")
            seen[key] = p.name
    assert not clashes, clashes


def test_each_form_family_keeps_its_class_compiler_and_c_emitter_in_its_own_folder():
    from cstab.forms import FAMILIES as REGISTERED

    assert set(REGISTERED) == set(FAMILIES)
    for family, files in FAMILIES.items():
        folder = ROOT / "forms" / family
        missing = [f for f in files + ("hdf5.py", "summary.py", "__init__.py") if not (folder / f).exists()]
        assert not missing, f"forms/{family} lacks {missing}"


def test_no_module_outside_a_form_family_imports_a_form_class_to_dispatch_on_it():
    """cgen/ and files/ know no form class: each family registers its parts with them."""
    modules = _modules()
    known = set(modules)
    offenders = {m: sorted(t for t in _imports(m, p, known) if t.startswith("cstab.forms.") and t.count(".") >= 3)
                 for m, p in modules.items() if m.startswith(("cstab.cgen", "cstab.files"))}
    assert not {m: t for m, t in offenders.items() if t}, offenders


def test_the_architecture_document_names_every_folder_and_how_to_add_a_form():
    doc = (ROOT.parent / "docs" / "architecture.md").read_text()
    folders = [p.name for p in ROOT.iterdir() if p.is_dir() and p.name not in ASIDE]
    assert all(f"{name}/" in doc for name in folders), [n for n in folders if f"{n}/" not in doc]
    assert "## Adding a form" in doc and "FAMILIES" in doc


# --- the extension points: a form cstab does not know ------------------------------------------
LIFT = """<?xml version="1.0"?>
<robot name="lift">
  <link name="base"/>
  <link name="carriage">
    <inertial><origin xyz="0 0 0.1"/><mass value="2.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="100" velocity="1"/>
  </joint>
</robot>
"""


def test_a_form_defined_in_the_tests_round_trips_through_hdf5_c_and_inspect(tmp_path):
    import json

    import numpy as np
    import pinocchio as pin
    from cbuild import compile_harness, run_harness
    from conftest import run_cli
    from gravity_form import Gravity

    from cstab import load
    from cstab.cgen import generate, operation_count
    from cstab.files.hdf5 import write
    from cstab.forms.base import Provenance
    from cstab.model.robots import load_robot

    urdf = tmp_path / "lift.urdf"
    urdf.write_text(LIFT)
    robot = load_robot(str(urdf))
    q = np.array([[0.0], [0.2], [0.5]])
    data = robot.model.createData()
    truth = np.array([pin.computeGeneralizedGravity(robot.model, data, x).copy() for x in q])
    assert np.allclose(truth, 2.5 * 9.81, rtol=1e-12)  # the lift's gravity does not depend on q
    form = Gravity(provenance=Provenance.of(robot), dropped=(), reference=np.zeros(1), tolerance=np.zeros(1),
                   tolerance_spec="0", g=truth[0])
    zeros = np.zeros_like(q)
    assert np.allclose(form.torque(q, zeros, zeros), truth, rtol=1e-15)

    path = tmp_path / "lift.h5"  # HDF5: written and read back through the registered part
    write(form, path)
    back = load(path)
    assert isinstance(back, Gravity) and np.array_equal(back.g, form.g)
    assert back.joint_names == ["lift"] and back.sha256 == robot.sha256

    header = generate(back, real="double")  # C: the registered emitter in the shared skeleton
    assert operation_count(back) == {"multiplications": 0, "additions": 0}
    for lang in ("c", "c++"):
        exe = compile_harness(tmp_path / lang, header, "cstab_lift", 1, lang)
        tau, inside = run_harness(exe, q, zeros, zeros)
        assert np.allclose(tau, truth, rtol=1e-15) and inside.tolist() == [1, 1, 1]

    text = run_cli("inspect", path, ok=True).output  # inspect: the registered summary, text and JSON
    assert "robot    lift" in text and f"gravity  lift {truth[0, 0]:.6g} N" in text
    s = json.loads(run_cli("inspect", path, "--format", "json", ok=True).output)
    assert s["kind"] == "gravity" and s["robot"] == "lift" and np.isclose(s["gravity"][0], truth[0, 0], rtol=1e-12)


UNMOVED_OPTION_ERRORS: set[str] = set()  # modules outside cli/ still raising OptionError, by name (none left)


def test_no_module_outside_the_command_line_raises_an_option_error():
    """The library raises domain errors (cstab/errors.py, naming the quantity and the value); cli/ maps
    them to options and exit codes."""
    raising = {str(p.relative_to(ROOT.parent)) for p in ROOT.rglob("*.py")
               if p.parent != ROOT / "cli" and re.search(r"raise\s+OptionError\b", p.read_text())}
    assert raising <= UNMOVED_OPTION_ERRORS, sorted(raising - UNMOVED_OPTION_ERRORS)


def test_no_library_error_is_told_apart_by_its_message_text():
    """A failed candidate, bad input and a refuted bound are told apart by their type: no module
    compares an exception's text (str(exc) == ..., ... in str(exc))."""
    found = [f"{p.relative_to(ROOT.parent)}: {m.group(0)}" for p in ROOT.rglob("*.py")
             for m in re.finditer(r"(==|!=|\bin)\s*str\((exc|error|e)\)|str\((exc|error|e)\)\s*(==|!=)", p.read_text())]
    assert not found, found


READS = {  # folder -> the folders its modules may import (docs/architecture.md, "Which folder reads which")
    "model": set(),
    "reduce": {"model"},
    "forms": {"model", "reduce"},
    "cgen": {"model", "reduce", "forms"},
    "files": {"model", "reduce", "forms", "cgen"},
    "fit": {"model", "forms", "files"},
    "analysis": {"model", "reduce", "forms", "cgen", "files", "fit"},
    "cli": {"model", "reduce", "forms", "cgen", "files", "fit", "analysis"},
}
WRITERS = ("__init__.py", "c.py", "hdf5.py", "summary.py")  # a form family's writers: they fill cgen/ and files/
SHARED = {"errors", "units", "resources", "version"}  # top-level modules every folder reads; they read no folder


def test_each_folder_reads_only_the_folders_the_architecture_document_lists():
    known = set(_modules())
    broken = []
    for name, path in _modules().items():
        parts = name.split(".")
        if len(parts) < 2 or name == "cstab.__main__":  # the front door reads any folder
            continue
        here = parts[1]
        for target in _imports(name, path, known):
            there = target.split(".")[1] if "." in target else ""
            if there in ("", here) or there in SHARED:
                continue
            if here in SHARED:  # errors, units, resources, version read no folder
                broken.append((name, target))
                continue
            allowed = READS.get(here, set())
            # a family's writers, and those of a family's own sub-package (computed/kinematics/: the frames)
            family_writer = (here == "forms" and "forms" in (path.parent.parent.name, path.parent.parent.parent.name)
                             and path.name in WRITERS and there in ("cgen", "files"))
            header_reader = name in ("cstab.forms.choose", "cstab.forms.native") and there == "cgen"
            if there not in allowed and not family_writer and not header_reader:
                broken.append((name, target))
    assert not broken, broken


def test_the_architecture_document_states_the_folder_rule_the_test_checks():
    text = (ROOT.parent / "docs" / "architecture.md").read_text()
    table = text.split("## Which folder reads which", 1)[1].split("\n## ", 1)[0]
    for folder, reads in READS.items():
        row = re.search(rf"^\| `{folder}/` \| ([^|]*) \|", table, re.M)
        assert row, folder
        listed = set(re.findall(r"`(\w+)/`", row.group(1)))
        assert listed == reads, (folder, listed, reads)
