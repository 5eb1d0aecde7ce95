"""Co-simulation: scenarios, the master, recording, input schedules, SSP export, run reports."""
