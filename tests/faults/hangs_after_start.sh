#!/bin/sh
# Fault process: starts and then never reports ready (publishes no status).
# Exercises the launcher's ready timeout (graph.ready_timeout_s): the run
# fails with "did not report ready" and this process is stopped.
exec sleep 600
