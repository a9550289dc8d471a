#!/usr/bin/env python3
"""Check how `hexacue run` ended: exit 0, the supervisor parked with no
latched fault, every process exited cleanly, the frame counts consistent,
and no process and no iceoryx2 file of the graph prefix left behind.
Nothing here depends on how fast or how loaded the host is: how many
frames a slow host loses or delays (deadline misses, the delivered
fraction, the latency) is printed, not judged; those figures are
`hexacue bench jitter`'s. Usage: check_run.py EXIT_CODE SUMMARY_JSON PREFIX"""
import glob
import json
import os
import sys

rc, summary_path, prefix = int(sys.argv[1]), sys.argv[2], sys.argv[3]
problems = []
if rc != 0:
    problems.append(f"hexacue run exited {rc}")
try:
    with open(summary_path) as f:
        s = json.load(f)
except (OSError, ValueError) as e:
    s = {}
    problems.append(f"no summary JSON: {e}")
if s:
    final = s.get("supervisor", {}).get("final_state")
    if final != "parked":
        problems.append(f"the supervisor ended {final!r}, not parked")
    fault = s.get("supervisor", {}).get("fault")
    if fault != "none":
        problems.append(f"the supervisor ended with fault {fault!r} latched")
    for p in s.get("processes", []):
        exits = p.get("exits", [])
        if exits != ["exit 0"]:
            problems.append(f"process {p.get('name')} exits {exits}")
    # The frame counts, whatever the timing: frames reached the servo,
    # never more than the input published, never more input frames than
    # the run's own length holds (the input's clock cannot run fast), one
    # latency per frame at the servo.
    inp, servo = s.get("input_frames", 0), s.get("servo_frames", 0)
    most = int(s.get("duration_s", 0) / 0.02) + 1
    if not 0 < servo <= inp <= most:
        problems.append(f"{servo} frames reached the servo of {inp} counted "
                        f"in a {s.get('duration_s')} s run")
    lat = s.get("latency_input_to_servo", {})
    if lat.get("samples") != servo:
        problems.append(f"{lat.get('samples')} latencies for {servo} frames at the servo")
    misses = sum(l.get("deadline_misses", 0) for l in s.get("links", []))
    stalls = sum(p.get("stalls", 0) for p in s.get("processes", []))
    print(f"run ended by {s.get('ended_by')}, supervisor {final} (fault {fault}), "
          f"{servo}/{inp} frames, {misses} deadline misses, {stalls} stalls, "
          f"latency p99.9 {lat.get('p99_9_ms')} ms (figures, not judged)")
# No process of the graph left: every child was named hexacue-<stage>.
for comm in glob.glob("/proc/[0-9]*/comm"):
    try:
        name = open(comm).read().strip()
        cmdline = open(comm.replace("comm", "cmdline")).read()
    except OSError:
        continue
    if name.startswith("hexacue-") and prefix in cmdline:
        problems.append(f"process {comm.split('/')[2]} ({name}) left behind")
left = glob.glob(f"/dev/shm/*{prefix}_*") + glob.glob(f"/tmp/iceoryx2/**/{prefix}_*", recursive=True)
if left:
    problems.append(f"iceoryx2 files left: {left}")
if problems:
    print("the main job did not end as it should:\n  " + "\n  ".join(problems))
    sys.exit(1)
print("the main job ended parked and left nothing behind")
