"""The models of contactkit: URDFs in `urdf/`, resolved as `package://contactkit/urdf/...`.

Everything loads offline; Drake's remote `drake_models` package is never needed.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pydrake.multibody.parsing import Parser

PACKAGE_NAME = "contactkit"
PACKAGE_DIR = Path(__file__).resolve().parent


def ConfigureParser(parser: Parser) -> None:
    """Registers the contactkit package with a `pydrake.multibody.parsing.Parser`."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.Add(PACKAGE_NAME, str(PACKAGE_DIR))  # pyright: ignore[reportArgumentType]


def model_url(filename: str) -> str:
    """The package URL of a file in `models/urdf/`, checking that it exists."""
    if not (PACKAGE_DIR / "urdf" / filename).is_file():
        raise FileNotFoundError(f"filename: no model {filename!r} in {PACKAGE_DIR / 'urdf'}")
    return f"package://{PACKAGE_NAME}/urdf/{filename}"
