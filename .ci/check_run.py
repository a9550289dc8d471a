#!/usr/bin/env python3
"""Check how `hexacue run` ended: exit 0, the supervisor parked, every
process exited cleanly, and no process and no iceoryx2 file of the graph
prefix left behind. Usage: check_run.py EXIT_CODE SUMMARY_JSON PREFIX"""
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
    for p in s.get("processes", []):
        exits = p.get("exits", [])
        if exits != ["exit 0"]:
            problems.append(f"process {p.get('name')} exits {exits}")
    if s.get("servo_frames", 0) < 0.95 * s.get("input_frames", 1):
        problems.append(f"{s.get('servo_frames')} of {s.get('input_frames')} frames reached the servo")
    print(f"run ended by {s.get('ended_by')}, supervisor {final}, "
          f"{s.get('servo_frames')}/{s.get('input_frames')} frames, "
          f"latency p99.9 {s.get('latency_input_to_servo', {}).get('p99_9_ms')} ms")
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
