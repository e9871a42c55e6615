"""`run.py report`: the simulator against the paper, every number labelled honestly."""
