"""Helpers shared by tests in more than one folder.

``tests/`` is on ``sys.path`` while pytest runs (it holds the root ``conftest.py``),
so these import as ``testkit.*``; the code under test is imported only by its
installed names (``gridpilot.*``).
"""
