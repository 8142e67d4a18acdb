"""The shipped mission files: a data package (see agents.shipped)."""
