"""gridpilot's Alembic environment; run it through :mod:`gridpilot.benchmarks.db.migrate`.

It is a package installed with the project, so the script location is found from
the installed files and no ``alembic.ini`` is needed at run time.
"""
