"""Where the project's files live: the repository of this (editable) install or checkout."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
MODELS = REPO / "models"  #: network and leg-model definitions (TOML)
HEXAPOD = MODELS / "hexapod.toml"  #: the hexapod network
LEG_PARAMS = MODELS / "legs.toml"  #: the leg model's parameters
SCENARIOS = REPO / "scenarios"  #: co-simulation scenarios and their reference traces
FMU_SRC = REPO / "fmu_src"  #: one folder per FMU
BUILD = REPO / "build"  #: the built FMUs
