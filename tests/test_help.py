"""--help: every command shows an example, the command list is not cut, and each text says what
its options and columns are."""

from __future__ import annotations

from conftest import run, run_cli


def test_every_subcommand_shows_an_example_and_the_list_is_not_cut():
    top = run("--help").output
    assert "..." not in top.split("Commands:")[1]
    for command in ("robots", "build", "excite", "fit", "inspect", "eval", "report", "simulate"):
        text = run(command, "--help").output
        assert "Examples:" in text and f"cstab {command}" in text, command
    assert "Seed of the random states" in run("report", "--help").output
    assert "interpolates between nodes" in run("eval", "--help").output
    assert "Tabulate JOINT" not in run("simulate", "--help").output


def test_report_help_names_its_columns_as_they_are():
    out = run_cli("report", "--help", ok=True).output
    assert "fifth" not in out and "two more" in out
