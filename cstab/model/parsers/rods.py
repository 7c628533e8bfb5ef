"""Built-in thin-rod models of the memo (rod1, rod3): parameters and URDF text."""

from __future__ import annotations

import ast
import math
import operator
import string
from dataclasses import dataclass
from pathlib import Path

import tomllib

from ...errors import InputError
from ...resources import data_dir

_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}


@dataclass(frozen=True)
class Param:
    """One parameter of a built-in model: its default and unit."""

    name: str
    default: float
    unit: str
    doc: str
    signed: bool  # offsets may be zero or negative; masses, lengths, inertias may not


@dataclass(frozen=True)
class RodModel:
    """A built-in model: its parameters and the URDF template they fill."""

    name: str
    summary: str
    params: dict[str, Param]
    derived: dict[str, str]
    template: Path

    def urdf(self, values: dict[str, float]) -> str:
        """URDF text of the model with `values` [SI units] overriding the defaults."""
        unknown = sorted(set(values) - set(self.params))
        if unknown:
            raise InputError(
                f"{self.name} has no parameter {', '.join(unknown)}; "
                f"valid names: {', '.join(self.params)}"
            )
        full = {name: p.default for name, p in self.params.items()} | values
        for name, value in full.items():
            if not math.isfinite(value):
                raise InputError(f" {name}={value} is not a finite number", "param")
            if not self.params[name].signed and value <= 0:
                raise InputError(
                    f" {name}={value} must be positive "
                    f"({self.params[name].doc} [{self.params[name].unit}])", "param"
                )
        filled = dict(full)
        for name, expr in self.derived.items():
            filled[name] = _evaluate(expr, full)
        text = string.Template(self.template.read_text()).substitute(
            {k: repr(float(v)) for k, v in filled.items()}
        )
        return text


def _evaluate(expr: str, names: dict[str, float]) -> float:
    """Value of an arithmetic expression over `names` (+ - * / ** only)."""

    def walk(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in names:
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -walk(node.operand)
        raise ValueError(f"unsupported expression {expr!r}")

    return walk(ast.parse(expr, mode="eval"))


def rod_models() -> dict[str, RodModel]:
    """The built-in models found in the robots/ data directory, by name."""
    models = {}
    for spec in sorted(data_dir("robots").glob("*.toml")):
        raw = tomllib.loads(spec.read_text())
        params = {
            name: Param(
                name=name,
                default=float(p["default"]),
                unit=p["unit"],
                doc=p["doc"],
                signed=bool(p.get("signed", False)),
            )
            for name, p in raw["params"].items()
        }
        models[spec.stem] = RodModel(
            name=spec.stem,
            summary=raw["summary"],
            params=params,
            derived=dict(raw.get("derived", {})),
            template=spec.parent / raw["template"],
        )
    return models


def parse_params(items: tuple[str, ...] | list[str]) -> dict[str, float]:
    """Parse `NAME=VALUE` strings of --param into a dict [SI units]."""
    values: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise InputError(f" {item!r} must have the form NAME=VALUE, e.g. m2=1.5", "param")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            raise InputError(f" {item!r}: {text!r} is not a number", "param") from None
    return values
