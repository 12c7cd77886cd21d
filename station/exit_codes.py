"""Exit codes of ``knit-station`` (scripts rely on these; never renumber)."""

OK = 0
FAILURE = 1  # an internal or unexpected failure
USAGE = 2  # wrong flags (argparse uses 2 as well)
BAD_INPUT = 3  # a mesh, constraint, knitout, knit graph, profile or .dat that cannot be used
MACHINE = 4  # the machine, link or simulator reported a fault or could not be reached
INTERRUPTED = 130  # stopped by SIGINT / SIGTERM
