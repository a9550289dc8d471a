#!/bin/sh
# Fault process: exits with status 1 as soon as it starts.
# Exercises the launcher's restart policy (backoff, then giving up after
# max_restarts within the window: the run ends with exit 1).
exit 1
