"""Simulating a trial: the scenario, the scene, the actuation wiring, the diagram, the trial and
its judge, golden traces, identities, views and plots. May import every layer below it and
``systems``; never ``campaign``."""
