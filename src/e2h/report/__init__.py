"""The report stage: per-subject and across-subject HTML reports (top layer)."""
