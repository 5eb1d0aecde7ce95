"""The FMU tables of docs/fmus.md agree with fmu_src/ as `fmi.catalog.discover` reads it: every
FMU folder is a row of every table that lists FMUs (first column `FMU`) and no other name is;
every FMU has a variables table (under a heading naming it), which lists its variables in
declaration order with their causality, type, start and unit (`<leg>` standing for each leg,
`<first preset>` for the network's first preset, `<first preset's>` for its r of the group; an output's start may be left out); the
default experiments are the manifests'."""

import re
from dataclasses import dataclass

from conftest import REPO

from obbcpg.core.legs import LEGS
from obbcpg.fmi.catalog import discover, network_of
from obbcpg.fmi.declarations import FmuDeclaration

FMUS_MD = REPO / "docs" / "fmus.md"
VARIABLES = ("variable", "causality", "type", "start", "unit", "meaning")  #: a variables table's header


@dataclass(frozen=True)
class Table:
    heading: str  #: the heading it stands under
    line: int  #: of its header row
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


def _cells(line: str) -> tuple[str, ...]:
    return tuple(cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1])


def tables(text: str) -> list[Table]:
    """The Markdown tables of a text, each with the heading above it."""
    found, heading, lines, k = [], "", text.splitlines(), 0
    while k < len(lines):
        if lines[k].startswith("#"):
            heading = lines[k].lstrip("#").strip()
        if lines[k].startswith("|"):
            end = next((j for j in range(k, len(lines)) if not lines[j].startswith("|")), len(lines))
            found.append(Table(heading, k + 1, _cells(lines[k]), tuple(_cells(row) for row in lines[k + 2:end])))
            k = end
            continue
        k += 1
    return found


def _fmu(cell: str) -> str:
    return cell.strip("`").removesuffix(".fmu")


def _start(cell: str, kind: str, name: str, variable: str = ""):
    """A start cell as a value of the variable's type (None for an empty cell)."""
    cell = cell.strip("`")
    if not cell:
        return None
    if cell == "<first preset>":
        return network_of(name).preset_names[0]
    if cell == "<first preset's>":  # r_<group>: the first preset's reversibility of the group
        network = network_of(name)
        return network.preset(network.preset_names[0]).r_by_group[variable.removeprefix("r_")]
    return {"Real": float, "Integer": int, "Boolean": {"true": True, "false": False}.get, "String": str}[kind](cell)


def _documented(table: Table, declaration: FmuDeclaration) -> list[tuple]:
    """The table's rows as (name, causality, type, start, unit), `<leg>` rows once per leg;
    an output with no start takes the declared one."""
    network = network_of(declaration.model_name)
    legs = network.legs if network else LEGS
    declared = {v.name: v for v in declaration.variables}
    rows = []
    for name, causality, kind, start, unit, _ in table.rows:
        for leg in (legs if "<leg>" in name else (None,)):
            expanded = name.strip("`").replace("<leg>", leg or "")
            value = _start(start, kind, declaration.model_name, expanded)
            if value is None and causality == "output" and expanded in declared:
                value = declared[expanded].start
            rows.append((expanded, causality, kind, value, unit or None))
    return rows


def _experiment(cell: str) -> tuple[float, float, float] | None:
    found = re.fullmatch(r"(\S+)\.\.(\S+) s, step (\S+) s", cell)
    return tuple(float(x) for x in found.groups()) if found else None


def problems(text: str) -> list[str]:
    """Every disagreement of the FMU tables of a fmus.md text with fmu_src/."""
    fmus = discover()
    out, with_variables = [], set()
    for table in tables(text):
        where = f"docs/fmus.md:{table.line}"
        if table.header[0] == "FMU":
            listed = [_fmu(row[0]) for row in table.rows]
            out += [f"{where}: no row for {name}" for name in fmus if name not in listed]
            out += [f"{where}: {name} is no FMU of fmu_src/" for name in listed if name not in fmus]
        if table.header[:2] == ("FMU", "default experiment"):
            out += [f"{where}: {row[0]} runs {row[1]}, its manifest {fmus[_fmu(row[0])].default_experiment}"
                    for row in table.rows if _fmu(row[0]) in fmus
                    and _experiment(row[1]) != fmus[_fmu(row[0])].default_experiment]
        if table.header == VARIABLES:
            named = [name for name in re.findall(r"(\w+)\.fmu", table.heading) if name in fmus]
            if not named:
                out.append(f"{where}: a variables table under {table.heading!r}, which names no FMU")
            for name in named:
                with_variables.add(name)
                declared = [(v.name, v.causality, v.type, v.start, v.unit) for v in fmus[name].variables]
                documented = _documented(table, fmus[name])
                wrong = [f"{where}: {name} declares {row}, the table does not" for row in declared
                         if row not in documented]
                wrong += [f"{where}: {name} does not declare {row}" for row in documented if row not in declared]
                if not wrong and documented != declared:
                    wrong.append(f"{where}: {name}'s variables are not in declaration order")
                out += wrong
    out += [f"docs/fmus.md: no variables table for {name}" for name in fmus if name not in with_variables]
    return out


def test_the_fmu_tables_of_fmus_md_agree_with_fmu_src():
    assert problems(FMUS_MD.read_text()) == []


def test_the_check_sees_a_missing_row_a_wrong_start_and_a_missing_table():
    text = FMUS_MD.read_text()
    broken = (text.replace("| `SignalTable.fmu` | 0..4 s, step 0.1 s |", "| `SignalTable.fmu` | 0..5 s, step 0.1 s |")
              .replace("| `r_i` | parameter | Integer | 3 |", "| `r_i` | parameter | Integer | 4 |")
              .replace("### MujocoHexapod.fmu", "### The MuJoCo body"))
    broken = "\n".join(line for line in broken.splitlines() if not line.startswith("| `MujocoHexapod.fmu` | a physical"))
    found = problems(broken)
    assert any(p.endswith("no row for MujocoHexapod") for p in found), found
    assert any("SignalTable.fmu` runs 0..5 s" in p for p in found), found
    assert any("ObbCpg declares ('r_i', 'parameter', 'Integer', 3, None), the table does not" in p for p in found)
    assert any("names no FMU" in p for p in found), found
    assert "docs/fmus.md: no variables table for MujocoHexapod" in found
