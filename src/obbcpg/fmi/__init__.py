"""FMU declarations, the version-neutral slave, the pythonfmu FMI 2 binding and the FMU builder."""
