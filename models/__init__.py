"""agvbench exact models: CP-SAT (``models.cpsat.solve_cpsat``) and MILP with Pyomo + HiGHS
(``models.milp.solve_milp``), sharing ``models.common`` (windows, bounds, plan extraction) and
``models.params.ExactParams``. Submodules are imported on demand (OR-Tools and Pyomo are
slow to import). Formulation: docs/model.md (section 10); results: docs/results/exact.md.
"""
