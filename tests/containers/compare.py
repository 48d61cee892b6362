"""Checks the containerized run: PostgreSQL's task rows against the fleets' CSV outputs and
the monitor's log against both.

Usage: compare.py [--quiet] WORK PHASE...
WORK holds NAME-PHASE.csv (punctual-sim -f csv), tasks.tsv (the tasks table, columns as
containers_test.sh selects them) and monitor.log (punctual-monitor's output). For every task
of the given phases: the fleet got a prediction (pred_mode) and ended it; PostgreSQL has the
task exactly once, finished, with the same robot, deadline, partial and total times,
prediction mode, verdict, slack, record count and judgement, and one history row when it was
completed; the monitor printed its prediction and its outcome. PostgreSQL holds no task the
fleets did not run. Exit 0 when all hold, else 1 with each difference on stderr.
"""
import csv
import glob
import os
import sys


def close(a, b, tol):
    return abs(float(a) - float(b)) <= tol


def main(argv):
    quiet = "--quiet" in argv
    args = [a for a in argv if a != "--quiet"]
    work, phases = args[0], args[1:]
    errors = []

    fleet = {}
    for phase in phases:
        files = sorted(glob.glob(os.path.join(work, f"*-{phase}.csv")))
        if len(files) != 2:
            errors.append(f"phase {phase}: {len(files)} fleet outputs, expected 2")
        for path in files:
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            if not rows:
                errors.append(f"{os.path.basename(path)}: no task rows")
            for r in rows:
                if r["task_id"] in fleet:
                    errors.append(f"{r['task_id']}: in two fleet outputs")
                fleet[r["task_id"]] = r

    db = {}
    with open(os.path.join(work, "tasks.tsv")) as f:
        for line in f:
            c = line.rstrip("\n").split("\t")
            if len(c) != 13:
                errors.append(f"tasks.tsv: unexpected line {line!r}")
                continue
            if c[0] in db:
                errors.append(f"{c[0]}: twice in PostgreSQL")
            db[c[0]] = c
    wanted_prefixes = tuple(phases)
    for task_id in db:
        if task_id.startswith(wanted_prefixes) and task_id not in fleet:
            errors.append(f"{task_id}: in PostgreSQL, run by no fleet")

    with open(os.path.join(work, "monitor.log"), errors="replace") as f:
        monitor = f.read().splitlines()
    predicted = set()
    outcomes = set()
    for line in monitor:
        words = line.split()
        if len(words) >= 3 and words[0] in ("predict", "outcome"):
            (predicted if words[0] == "predict" else outcomes).add(words[2])

    judged = 0
    for task_id, r in sorted(fleet.items()):
        if not r["pred_mode"]:
            errors.append(f"{task_id}: the fleet got no prediction")
        if task_id not in predicted:
            errors.append(f"{task_id}: the monitor printed no prediction")
        if task_id not in outcomes:
            errors.append(f"{task_id}: the monitor printed no outcome")
        c = db.get(task_id)
        if c is None:
            errors.append(f"{task_id}: not in PostgreSQL")
            continue
        (_, robot, state, end, deadline, pt, tt, mode, verdict, slack, count, correct,
         history) = c
        want_correct = {"1": "t", "0": "f", "": ""}[r["prediction_correct"]]
        judged += want_correct != ""
        checks = [
            ("robot", robot == r["robot"], robot, r["robot"]),
            ("state", state == "finished", state, "finished"),
            ("end", end == r["end"], end, r["end"]),
            ("deadline_s", close(deadline, r["deadline_s"], 1e-3), deadline, r["deadline_s"]),
            ("partial_time_s", close(pt or "nan", r["partial_time_s"], 1e-3), pt, r["partial_time_s"]),
            ("total_time_s", close(tt or "nan", r["total_time_s"], 1e-3), tt, r["total_time_s"]),
            ("prediction_mode", mode.lower() == r["pred_mode"].lower(), mode, r["pred_mode"]),
            ("verdict", verdict.lower() == r["pred_verdict"].lower(), verdict, r["pred_verdict"]),
            ("history_count", count == r["pred_history_count"], count, r["pred_history_count"]),
            ("prediction_correct", correct == want_correct, correct, want_correct),
            ("history rows", history == ("1" if r["end"] == "completed" else "0"), history,
             "1 if completed"),
        ]
        if r["pred_slack_s"] not in ("", "nan") and slack not in ("", None):
            checks.append(("slack_s", close(slack, r["pred_slack_s"], 1e-3), slack, r["pred_slack_s"]))
        for what, ok, got, want in checks:
            if not ok:
                errors.append(f"{task_id}: {what} is {got!r} in PostgreSQL, {want!r} in the fleet's output")

    if errors:
        if not quiet:
            for e in errors[:40]:
                print("compare:", e, file=sys.stderr)
            if len(errors) > 40:
                print(f"compare: ... and {len(errors) - 40} more", file=sys.stderr)
        return 1
    if not quiet:
        print(f"compare: phases {' '.join(phases)}: {len(fleet)} tasks, each predicted, ended, "
              f"in PostgreSQL once with the fleet's values ({judged} judged) and seen by the monitor")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
