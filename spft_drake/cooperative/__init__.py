"""Several platforms carrying one component: the cooperative alignment run (issue 36).

``load_cooperative_run("diagrams/cooperative.yaml")`` reads and resolves the
scenario, ``build_cooperative_diagram`` wires the diagram and
``run_cooperative`` simulates it (docs/cooperative.md).
"""
