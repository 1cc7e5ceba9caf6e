"""The paper's experiments (sections 2.3.2, 4.1, 4.2) on the simulated station, and the report."""
