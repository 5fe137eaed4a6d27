"""Closed-loop GSR-bench evaluation: episode runner, metrics, reports.

``robosr.bench.runner.run_episode`` / ``run_benchmark`` run agents on tasks;
``robosr.bench.metrics`` turns episode records into Task Progress, the 4-way
classes and the failure categories; ``robosr.bench.report`` writes
``summary.json``, ``table.md`` and plots.
"""
