"""agvbench: bench."""
