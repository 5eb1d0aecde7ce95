"""The model maths: no FMI, no plotting; standard library and numpy only."""
