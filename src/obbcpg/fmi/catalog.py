"""The project's FMUs: every folder of fmu_src/ that holds an fmu.toml is one.

The builder, the checker, the reference generator and the run report find FMUs here,
by model name, so that adding an FMU is adding a folder. A user's FMU folder anywhere
(`obbcpg build PATH/TO/FOLDER`) reads as one of them (`folder_declaration`).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from ..core.network import NetworkModel
from ..paths import DATA, FMU_SRC
from .declarations import MANIFEST, FmuDeclaration, load_declaration, network_file


def discover(source: Path = FMU_SRC) -> dict[str, FmuDeclaration]:
    """Model name -> declaration of every FMU folder (one holding fmu.toml), sorted by name."""
    found = {}
    for manifest in sorted(source.glob(f"*/{MANIFEST}")):
        declaration = load_declaration(manifest.parent)
        if declaration.model_name != manifest.parent.name:
            raise ValueError(f"{manifest}: model_name = {declaration.model_name!r} must be the folder's name")
        found[declaration.model_name] = declaration
    return found


def folder_declaration(folder: Path) -> FmuDeclaration:
    """The declaration of an FMU folder anywhere (fmu_src/<Name>/ of a user's folder): the files
    it names relative to the folder's parent's parent (as in the package: fmu_src/<Name>/ -> .),
    a `variables_from` not beside it the package's (`../_shared/network_cpg.toml`). ValueError
    for a folder without fmu.toml or whose model_name is not the folder's name."""
    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        raise ValueError(f"{folder}: no {MANIFEST} (an FMU folder holds its manifest, README \"A CPG of your own\")")
    declaration = load_declaration(folder, folder.resolve().parent.parent, FMU_SRC / "_shared")
    if declaration.model_name != folder.resolve().name:
        raise ValueError(f"{folder / MANIFEST}: model_name = {declaration.model_name!r} must be the folder's name")
    return declaration


@lru_cache(maxsize=None)
def _catalog(source: Path) -> dict[str, FmuDeclaration]:
    return discover(source)


def declaration_of(model_name: str) -> FmuDeclaration | None:
    """The declaration of one of our FMUs by its model name, None for an FMU that is not ours."""
    return _catalog(FMU_SRC).get(model_name)


def network_of(model_name: str) -> NetworkModel | None:
    """The network a CPG FMU is built from, None if the FMU has none or is not ours."""
    declaration = declaration_of(model_name)
    if declaration is None or declaration.network is None:
        return None
    return network_file(str(DATA / declaration.network))
