"""The shared factory-floor simulator. It decides nothing: deciding parts come in via sim.protocols."""
