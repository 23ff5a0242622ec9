"""Replaying recordings through alternative filters, and the metrics to compare them."""
