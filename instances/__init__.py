"""agvbench: instances."""
