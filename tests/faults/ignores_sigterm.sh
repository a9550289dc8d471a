#!/bin/sh
# Fault process: ignores SIGTERM and keeps running.
# Exercises the launcher's stop escalation: SIGTERM, then SIGKILL after
# graph.stop_timeout_s. (Launched with ready = "spawned".)
trap '' TERM
while :; do sleep 0.05; done
