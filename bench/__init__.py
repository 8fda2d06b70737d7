"""Benchmarks of the stack (``make bench``): each figure next to a baseline from the same run."""
