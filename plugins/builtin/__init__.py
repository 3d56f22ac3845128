"""The built-in planners, one module and one class each, registered as entry points."""
