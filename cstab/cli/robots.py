"""`cstab robots`: the robots cstab knows by name, and the built-in models' parameters."""

from __future__ import annotations

import json

import click

from .context import library_errors
from .options import format_option


@click.command(short_help="List the robots cstab knows by name.")
@format_option(("text", "json"), "text, or json with each built-in model's parameters.")
@library_errors
def robots(fmt: str) -> None:
    """List the robots that can be named (a URDF path works too).

    Built-in models take --param NAME=VALUE; the others are example-robot-data's URDFs
    (file stems and its loader names). Any other robot: give its URDF file's path.

    \b
    Examples:
      cstab robots
      cstab robots --format json | jq 'keys'
    """
    from ..model.robots import robot_names
    from ..model.parsers.rods import rod_models

    names = robot_names()
    if fmt == "json":
        models = rod_models()
        out = {
            name: {"description": desc}
            | ({"parameters": {p.name: {"default": p.default, "unit": p.unit, "doc": p.doc}
                               for p in models[name].params.values()}} if name in models else {})
            for name, desc in names.items()
        }
        click.echo(json.dumps(out, indent=2))
        return
    width = max(len(n) for n in names)
    for name, desc in names.items():
        click.echo(f"{name:<{width}}  {desc}")
    for model in rod_models().values():
        params = ", ".join(f"{p.name}={p.default:g} [{p.unit}]" for p in model.params.values())
        click.echo(f"\n{model.name} parameters: {params}")
