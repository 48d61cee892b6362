#!/usr/bin/python3
"""dashboard.Browser: headless Chromium on punctual-dashboard while a scripted fleet of 200
robots runs through punctual-service (PostgreSQL from the PG* variables, e.g. pg_virtualenv).
Checks that the robots appear on the map and move, that each task predicted MISS is shown as
such in the tasks table within 1 s of the prediction, and that outcomes are listed; keeps
screenshots in --artifacts. Exit 77 (skipped) without PostgreSQL unless PUNCTUAL_REQUIRE_PG=1."""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from browser import MISS_ROWS_JS, ROBOTS_JS, chromium, wait_for  # noqa: E402

ROBOTS = 200

p = argparse.ArgumentParser()
for name in ("dashboard", "service", "fleet", "config", "qos", "artifacts"):
    p.add_argument("--" + name, required=True)
a = p.parse_args()

if not os.environ.get("PGHOST") and not os.environ.get("PGPORT"):
    if os.environ.get("PUNCTUAL_REQUIRE_PG") == "1":
        sys.exit("browser_test: PUNCTUAL_REQUIRE_PG=1 and no PostgreSQL (PGHOST/PGPORT unset)")
    print("browser_test: no PostgreSQL (PGHOST/PGPORT unset): skipped")
    sys.exit(77)

os.makedirs(a.artifacts, exist_ok=True)
work = tempfile.mkdtemp(prefix="punctual-browser-")
domain = os.environ.get("PUNCTUAL_TEST_DOMAIN", "61")
partition = f"dash-browser-{os.getpid()}"
database = f"punctual_browser_{os.getpid()}"
dds = ["--domain", domain, "--partition", partition, "--qos-profiles", a.qos,
       "--participant-profile", "punctual_participant_local"]
procs = []


def start(name, cmd, **kw):
    log = open(os.path.join(work, name + ".log"), "w")
    proc = subprocess.Popen(cmd, stdout=kw.pop("stdout", log), stderr=log, text=True, **kw)
    procs.append(proc)
    return proc


def log_has(name, text):
    with open(os.path.join(work, name + ".log")) as f:
        return text in f.read()


def stop_all():
    for proc in reversed(procs):
        if proc.poll() is None:
            proc.terminate()
    for proc in procs:
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()


# A plain map of the fleet's floor (60 x 52 m at 0.1 m, a wall around it) with its docks.
maps = os.path.join(work, "maps")
os.makedirs(maps)
w, h = 640, 520
pixels = bytearray([254]) * (w * h)
for x in range(w):
    for y in (0, 1, h - 2, h - 1):
        pixels[y * w + x] = 0
for y in range(h):
    for x in (0, 1, w - 2, w - 1):
        pixels[y * w + x] = 0
with open(os.path.join(maps, "warehouse-a.pgm"), "wb") as f:
    f.write(b"P5\n%d %d\n255\n" % (w, h) + bytes(pixels))
with open(os.path.join(maps, "warehouse-a.yaml"), "w") as f:
    f.write("image: warehouse-a.pgm\nresolution: 0.1\norigin: [-1.0, -1.0, 0.0]\nstations:\n")
    for i in range(0, ROBOTS, 20):
        f.write(f"  - {{name: row-{i // 20 + 1}, x: -0.5, y: {1.0 + 5.0 * (i // 20)}}}\n")

driver = None
ok = False
try:
    subprocess.run(["createdb", database], check=True)
    start("service", [a.service, "--config", a.config, "--database", f"dbname={database}",
                      "--journal-dir", os.path.join(work, "journal"), "--min-history", "3",
                      "--early-warning", "--log-level", "warn", *dds[:4], "--participant-profile",
                      "punctual_participant_local"])
    dash = start("dashboard", [a.dashboard, "--listen", "127.0.0.1:0", "--maps", maps, *dds])
    wait_for("the dashboard serving", lambda: log_has("dashboard", "serving http") or dash.poll() is not None, 20)
    with open(os.path.join(work, "dashboard.log")) as f:
        m = re.search(r"serving (http://\S+)", f.read())
    assert m, "the dashboard did not start: " + open(os.path.join(work, "dashboard.log")).read()
    url = m.group(1)

    driver = chromium(1600, 1000)
    driver.execute_cdp_cmd("Performance.enable", {})
    driver.get(url)
    wait_for("the page connected", lambda: driver.execute_script("return document.getElementById('conn').textContent") == "live", 20)

    # A plain HTTP client on the event stream beside the browser: when each MISS is on the wire.
    wire = {}

    def read_stream():
        import json
        import urllib.request
        with urllib.request.urlopen(url + "api/v1/events", timeout=120) as stream:
            for raw in stream:
                line = raw.decode("utf-8", "replace")
                if line.startswith("data: ") and '"verdict":"miss"' in line:
                    r = json.loads(line[6:])
                    t = r.get("task") if isinstance(r, dict) else None
                    # A robot's row names its task as an object, other events by its id.
                    task = t.get("id") if isinstance(t, dict) else t if isinstance(t, str) else None
                    if task and task not in wire and r.get("risk") == "miss":
                        wire[task] = int(time.time() * 1000)

    threading.Thread(target=read_stream, daemon=True).start()

    # The fleet: its stdout lines stamped as they arrive.
    fleet = start("fleet", [a.fleet, *dds[:6], "--robots", str(ROBOTS), "--history", "3", "--live", "1",
                            "--speed", "4", "--period", "250"], stdout=subprocess.PIPE)
    predictions = {}  # task -> (verdict, mode, unix ms)
    events = {"ready": None, "done": None}

    def read_fleet():
        for line in fleet.stdout:
            parts = line.split()
            if parts and parts[0] == "prediction":
                predictions[parts[2]] = (parts[4], parts[3], int(parts[5]))
            elif parts and parts[0] in events:
                events[parts[0]] = time.monotonic()

    threading.Thread(target=read_fleet, daemon=True).start()
    t0 = time.monotonic()
    wait_for("the fleet's history published", lambda: events["ready"] or fleet.poll() is not None, 60)
    print(f"browser_test: the history of the fleet's route (3 tasks) published in {time.monotonic() - t0:.1f} s")
    assert events["ready"], "the fleet stopped: " + open(os.path.join(work, "fleet.log")).read()

    # Robots appear and move.
    first = wait_for(f"{ROBOTS} robots on the map",
                     lambda: (lambda r: r if len(r) >= ROBOTS else None)(driver.execute_script(ROBOTS_JS)), 20)
    time.sleep(1.5)
    later = driver.execute_script(ROBOTS_JS)
    moved = [k for k in first if k in later and (abs(later[k][0] - first[k][0]) + abs(later[k][1] - first[k][1])) > 0.05]
    print(f"browser_test: {len(first)} robots on the map, {len(moved)} moved in 1.5 s")
    assert len(moved) >= ROBOTS * 3 // 4, f"only {len(moved)} of {len(first)} robots moved"

    # Every MISS prediction is shown within 1 s of its arrival from the service.
    slow = [f"robot-{i:03d}" for i in range(1, ROBOTS + 1) if i % 10 == 3]
    shown = {}
    deadline = time.monotonic() + 40
    shot = False
    while time.monotonic() < deadline:
        # The time is the page's own when it looked (same machine clock as the fleet's).
        now_ms, rows = driver.execute_script(MISS_ROWS_JS)
        for task in rows:
            if task not in shown:
                shown[task] = now_ms
        misses = [t for t, (v, mode, _) in predictions.items() if v == "miss" and mode == "prediction"]
        if not shot and len(shown) >= len(slow) // 2:
            driver.save_screenshot(os.path.join(a.artifacts, "dashboard-browser.png"))
            shot = True
        if len(misses) >= len(slow) and all(t in shown for t in misses):
            break
        time.sleep(0.03)
    misses = {t: ms for t, (v, mode, ms) in predictions.items() if v == "miss" and mode == "prediction"}
    meets = [t for t, (v, mode, _) in predictions.items() if v == "meet" and mode == "prediction"]
    print(f"browser_test: {len(predictions)} predictions: {len(misses)} MISS, {len(meets)} MEET")
    assert len(misses) >= len(slow), f"expected a MISS for each of {len(slow)} slow robots, got {len(misses)}"
    delays = sorted(shown[t] - ms for t, ms in misses.items() if t in shown)
    missing = [t for t in misses if t not in shown]
    assert not missing, f"MISS never shown for {missing[:5]}"
    print(f"browser_test: MISS shown after its prediction: median {delays[len(delays) // 2]} ms, "
          f"max {delays[-1]} ms over {len(delays)} tasks")
    on_wire = sorted(wire[t] - ms for t, ms in misses.items() if t in wire)
    if on_wire:
        print(f"browser_test: MISS on the event stream after its prediction: median {on_wire[len(on_wire) // 2]} ms, "
              f"max {on_wire[-1]} ms")
    assert delays[-1] <= 1000, f"a MISS took {delays[-1]} ms to show"
    # Drawn as such on the map too.
    robots = driver.execute_script(ROBOTS_JS)
    assert sum(1 for r in slow if robots.get(r, [0, 0, ""])[2] == "miss") >= 1, "no MISS-coloured robot on the map"

    # The tasks end: outcomes listed, judged.
    wait_for("the fleet done", lambda: events["done"] or fleet.poll() is not None, 60)
    count = "return document.querySelectorAll('#outcomes tbody tr').length"
    wait_for("outcomes listed", lambda: driver.execute_script(count) >= 50, 20)
    rows = driver.execute_script(count)
    judged = driver.execute_script(
        "return [...document.querySelectorAll('#outcomes tbody tr .badge')].map(b => b.textContent)")
    print(f"browser_test: {rows} outcomes listed; judged right {judged.count('right')}, wrong {judged.count('wrong')}")
    assert judged.count("right") > 0
    driver.save_screenshot(os.path.join(a.artifacts, "dashboard-browser-end.png"))
    metrics = {m["name"]: m["value"] for m in driver.execute_cdp_cmd("Performance.getMetrics", {})["metrics"]}
    print("browser_test: the page's main thread over the run: " + ", ".join(
        f"{k} {metrics.get(k, 0):.2f} s" for k in ("TaskDuration", "ScriptDuration", "LayoutDuration", "RecalcStyleDuration")))
    ok = True
finally:
    if driver is not None:
        if not ok:
            try:
                driver.save_screenshot(os.path.join(a.artifacts, "dashboard-browser-failed.png"))
            except Exception:  # noqa: BLE001
                pass
        driver.quit()
    stop_all()
    subprocess.run(["dropdb", "--if-exists", database], check=False)
    if not ok:
        for name in ("service", "dashboard", "fleet"):
            path = os.path.join(work, name + ".log")
            if os.path.exists(path):
                print(f"---- {name}.log (last lines)")
                print("".join(open(path).readlines()[-20:]))
    shutil.rmtree(work, ignore_errors=True)
print(f"browser_test: ok; screenshots in {a.artifacts}")
