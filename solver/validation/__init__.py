"""`wcsph validate`: the cases' declared checks (checks.py), their runs (runner.py), the report (report.py)."""
