"""Adapter tests (a package, so that basenames such as test_paths.py may repeat test/core's)."""
