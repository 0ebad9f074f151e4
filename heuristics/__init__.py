"""agvbench: heuristics."""
