"""The bottom layer: imports nothing of the project. Errors, atomic files and digests, config-file
reading, the command runner and its shared flags, the Ray session (auth, connection), float16."""
