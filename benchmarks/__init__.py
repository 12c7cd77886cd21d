"""Benchmark scripts (figures against the issues' targets). Run each from the repository root
as ``.venv/bin/python -m benchmarks.<name>`` (e.g. ``-m benchmarks.planner``); this file makes
the folder a package so that form never lets benchmarks/planner.py shadow the planner package.
"""
