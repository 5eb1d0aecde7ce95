"""Conformance: Cross-Check files, the independent reference generator, the checker."""
