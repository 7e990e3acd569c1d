"""The description of a study: the experiment file (machine, task, load, variants, settings), checked."""
