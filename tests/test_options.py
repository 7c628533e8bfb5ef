"""One meaning per option name: every command of the `cstab` group that takes an option takes it
as the same kind of value (cli/options.py's table), and old spellings whose meaning moved are
refused with the new one, never misread."""

from __future__ import annotations

import re

import click
import pytest
from conftest import run_cli

from cstab.cli import cli, options


def commands(group: click.Group = cli, path: str = "cstab") -> dict[str, click.Command]:
    """Every command under `group`, nested groups walked, by its command line ('cstab eval')."""
    found = {}
    for name, command in group.commands.items():
        if isinstance(command, click.Group):
            found |= commands(command, f"{path} {name}")
        else:
            found[f"{path} {name}"] = command
    return found


def takers() -> dict[str, list[tuple[str, click.Option]]]:
    """Each option name (-o and --output alike), hidden ones included, with the commands taking it."""
    names: dict[str, list[tuple[str, click.Option]]] = {}
    for path, command in commands().items():
        for param in command.params:
            if isinstance(param, click.Option):
                for name in param.opts + param.secondary_opts:
                    names.setdefault(name, []).append((path, param))
    return names


def shared() -> dict[str, list[tuple[str, click.Option]]]:
    return {name: used for name, used in takers().items() if len(used) > 1}


def meaning(option: click.Option) -> tuple:
    """What an option's value is: its type, flag, count or repeatable, and what its metavar names
    first (LINK, MASS, E, SIZE, [JOINT=]M: `MASS,CX,...` and `MASS` are both a load's mass first)."""
    head = option.metavar.split(",")[0] if option.metavar else None
    return option.type.name, option.is_flag, option.count, option.multiple, head


def test_the_walk_finds_every_command_and_the_options_they_share():
    assert {"cstab build", "cstab fit", "cstab eval", "cstab excite", "cstab simulate"} <= set(commands())
    assert {"--payload", "--load", "--max-error", "--resolution", "--format", "--force", "-o"} <= set(shared())


@pytest.mark.parametrize("name", sorted(shared()))
def test_an_option_name_means_one_thing_in_every_command(name):
    kinds: dict[tuple, list[str]] = {}
    for path, option in shared()[name]:
        kinds.setdefault(meaning(option), []).append(path)
    assert len(kinds) == 1, f"{name} means {len(kinds)} things: {kinds}"


def test_payload_is_always_a_link_and_load_never_is():
    names = takers()
    payload, load = dict(names["--payload"]), dict(names.get("--load", []))
    assert {"cstab build", "cstab fit", "cstab excite"} <= {p for p, o in payload.items() if not o.hidden}
    for path, option in payload.items():
        assert option.metavar == "LINK" and option.type.name == "text", (path, option.metavar, option.type)
    assert {"cstab eval", "cstab excite", "cstab simulate"} <= set(load)
    for path, option in load.items():
        assert option.metavar != "LINK" and option.metavar.startswith("MASS"), (path, option.metavar)
        assert isinstance(option.type, options.LoadType), (path, option.type)
    assert "--payload-frame" not in {n for n, used in names.items() if any(not o.hidden for _, o in used)}


def test_the_table_atop_options_lists_every_shared_option():
    table = options.__doc__
    missing = [name for name in shared() if not re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", table)]
    assert not missing, f"options more than one command takes, missing from cli/options.py's table: {missing}"


OLD_SPELLINGS = [
    (("eval", "t.h5", "--q", "0,0,0", "--payload", "2,0,0,0.05"),
     "--payload names the link a load rides on; give the load itself as --load 2,0,0,0.05"),
    (("eval", "t.h5", "--q", "0,0,0", "--payload", "tool0"), "eval takes no link"),
    (("simulate", "rod3", "--payload", "1"), "give the load itself as --load 1"),
    (("simulate", "rod3", "--payload", "3", "--payload-known"), "give the load itself as --load 3"),
    (("simulate", "rod3", "--load", "3", "--payload-known"), "--payload-known is now --load-known"),
    (("simulate", "rod3", "--payload", "tool0"), "give the load's mass as --load MASS"),
    (("simulate", "rod3", "--load", "2,0,0,0.05"), "give the load's mass alone"),
    (("excite", "ur5", "--simulate", "--payload", "2,0,0,0.05", "--payload-frame", "tool0", "-o", "x.csv"),
     "give the load itself as --load 2,0,0,0.05"),
    (("excite", "ur5", "--simulate", "--load", "2,0,0,0.05", "--payload-frame", "tool0", "-o", "x.csv"),
     "--payload-frame is now --payload: give --payload tool0 --load MASS,CX,CY,CZ"),
    (("build", "rod3", "--payload", "2", "-o", "x.h"), "--payload names the link a load rides on (a link"),
    (("fit", "rod3", "--data", "log.csv", "--payload", "1,0,0,0", "-o", "x.h5"), "not the load's values"),
]


@pytest.mark.parametrize(("args", "message"), OLD_SPELLINGS, ids=[" ".join(a) for a, _ in OLD_SPELLINGS])
def test_an_old_spelling_is_a_usage_error_saying_the_new_one(fresh_dir, args, message):
    done = run_cli(*args)
    errors = [line for line in done.output.splitlines() if line.startswith("Error:")]
    assert done.exit_code == 2 and len(errors) == 1 and message in errors[0], done.output
    assert "Traceback" not in done.output and not any(fresh_dir.iterdir())


def test_the_new_spellings_parse(fresh_dir):
    """--payload LINK and --load MASS,... reach excite's simulated log (a load on rod3's link3)."""
    done = run_cli("excite", "rod3", "--simulate", "--seconds", "0.1", "--payload", "link3", "--load",
                   "0.5,0,0,0.1", "-o", "log.csv", ok=True)
    assert done.exit_code == 0 and (fresh_dir / "log.csv").read_text().count("\n") > 10
    assert run_cli("excite", "rod3", "--payload", "link3", "-o", "x.csv").exit_code == 1  # --payload places --load
