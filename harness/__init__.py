"""Harness layer: references, comparison, batch runs, reports and the regression gate."""
