"""Tests that run the programs that read cummins' exports (OpenFAST HydroDyn's driver, GNU
Octave, an independent BEMIO reader, python-control) on exported files."""
