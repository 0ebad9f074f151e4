"""agvbench heuristics: the paper's SA/LNS task assignment (``sa``, ``lns``, ``incremental``,
``acceptance``, ``assigners``, ``plots``) and the route planning / conflict rules / AGV
policies the simulator is given."""
