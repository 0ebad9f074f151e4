"""agvbench: models."""
