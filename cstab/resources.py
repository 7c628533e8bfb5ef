"""Locate the data shipped with cstab (built-in robots, schemas, C templates)."""

from __future__ import annotations

import string
from importlib import resources
from pathlib import Path

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


_IN_CHECKOUT = {"firmware_example": "examples/firmware"}  # where a source checkout keeps what a wheel puts in cstab/


def data_dir(name: str) -> Path:
    """Directory of shipped data `name` ("robots", "schemas", "templates" or "firmware_example").

    An installed wheel carries them inside the package; a source checkout
    (editable install) keeps robots/, schemas/ and examples/firmware/ at the top level.
    """
    installed = Path(str(resources.files("cstab") / name))
    if installed.is_dir():
        return installed
    return _SOURCE_ROOT / _IN_CHECKOUT.get(name, name)


def render(template: str, **fields: object) -> str:
    """Fill a C template from templates/ (string.Template placeholders: ${p}, ${P}, ...)."""
    return string.Template((data_dir("templates") / template).read_text()).substitute(fields)
