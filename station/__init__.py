"""Station: jobs, persistent queue, unattended worker, CLI and the Textual UI (top layer)."""
