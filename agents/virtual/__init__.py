"""The virtual robot: the default embedded backend behind the driver interfaces."""
