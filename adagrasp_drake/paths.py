"""Where the shipped models live (source checkout or installed wheel), and a parser for them."""

from pathlib import Path

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

PACKAGE_NAME = "adagrasp_models"
"""The name in ``models/package.xml``; model URIs read ``package://adagrasp_models/...``."""


def models_dir() -> Path:
    """The folder holding ``package.xml``: inside the installed package, else the checkout's."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "models", here.parent / "models"):
        if (candidate / "package.xml").is_file():
            return candidate
    raise FileNotFoundError(f"no models/package.xml next to {here}")


def diagrams_dir() -> Path:
    """The folder of scenario and derived-data YAML files (``diagrams/`` of the checkout)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "diagrams", here.parent / "diagrams"):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"no diagrams/ folder next to {here}")


def package_xml() -> Path:
    """The ``package.xml`` to register with a Drake ``PackageMap``."""
    return models_dir() / "package.xml"


def make_parser(plant: MultibodyPlant) -> Parser:
    """A parser that resolves ``package://adagrasp_models`` offline from the shipped package.xml."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package_xml()))
    return parser
