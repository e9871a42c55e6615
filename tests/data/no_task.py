"""A Python file with no task in it."""
VALUE = 1
