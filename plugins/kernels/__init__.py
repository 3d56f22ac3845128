"""Shared compiled machinery for the built-in planners: padded grids, neighbour
tables, heuristics, an array-based binary heap, path extraction and the slice
driver that lets compiled kernels honour time limits.

Working arrays are always allocated by numpy on the Python side and handed to the
kernels, so the measuring harness (tracemalloc) sees every byte of search state.
"""
