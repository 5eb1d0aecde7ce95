"""What the runner reads of an FMU's modelDescription.xml (FMI 2.0 or 3.0, co-simulation):
its identity and its variables, FMI 3 types named as FMI 2's (Float64 Real, Int32 Integer),
with their limits: a Real's or Integer's min and max, a String's choices at the end of its
description (fmi.declarations.CHOICES, how obbcpg's FMUs write them)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..fmi.declarations import choices_of
from .system import Variable

#: FMI 3 value types as the runner names them (FMI 2 names).
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}


@dataclass(frozen=True)
class ModelDescription:
    """An FMU's modelDescription.xml as one instance of it sees it."""

    token: str  #: guid (FMI 2) or instantiationToken (FMI 3)
    model_identifier: str
    model_name: str
    variables: dict[str, Variable]  #: name -> the variable of the instance (time left out)
    fmi_version: int  #: 2 or 3


def _typed_start(variable_type: str, text: str | None) -> Any:
    if text is None:
        return None
    if variable_type == "Real":
        return float(text)
    if variable_type in ("Integer", "Enumeration"):
        return int(text)
    if variable_type == "Boolean":
        return text in ("true", "1")
    return text


def read_model_description(instance: str, fmu: Path, where: str) -> ModelDescription:
    """The modelDescription.xml of the FMU file `fmu`, its variables those of `instance`;
    ValueError of one line naming `where` (the scenario's entry) for a file that is no
    readable FMI 2 or 3 co-simulation FMU."""
    from fmpy import read_model_description as fmpy_read

    try:
        md = fmpy_read(str(fmu), validate=False)
    except Exception as error:  # fmpy raises bare Exceptions for a bad zip or XML
        raise ValueError(f"{where} = {str(fmu)!r}: not a readable FMU ({error})") from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise ValueError(f"{where} = {str(fmu)!r}: FMI version {md.fmiVersion}, the runner needs FMI 2.0 or 3.0")
    if md.coSimulation is None:
        raise ValueError(f"{where} = {str(fmu)!r}: not a co-simulation FMU")
    variables = {}
    for v in md.modelVariables:
        if v.causality == "independent":  # FMI 3 time
            continue
        kind = _FMI3_TYPES.get(v.type, v.type)
        limits = [_typed_start(kind, getattr(v, key, None)) if kind in ("Real", "Integer") else None
                  for key in ("min", "max")]
        choices = choices_of(v.description or "") if kind == "String" else None
        variables[v.name] = Variable(instance, v.name, kind, v.causality, v.variability,
                                     v.valueReference, _typed_start(kind, v.start), *limits, choices)
    token = md.guid if md.fmiVersion == "2.0" else md.instantiationToken
    return ModelDescription(token, md.coSimulation.modelIdentifier, md.modelName, variables, int(md.fmiVersion[0]))
