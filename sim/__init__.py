"""The shared factory-floor simulator.

It decides nothing: the deciding parts come in through the protocols of ``sim.protocols``.
"""
