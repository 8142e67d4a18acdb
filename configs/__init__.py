"""The shipped robot files, Zenoh profiles and swarm files: a data package (see agents.shipped)."""
