#!/usr/bin/python3
"""Saves a screenshot of a running punctual-dashboard once it shows `--robots` robots and
`--judged` judged predictions. Used by deploy/dashboard-screenshot.sh.
Usage: dashboard_screenshot.py URL OUT.png [--robots N] [--judged N] [--timeout S] [--settle S]"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "dashboard"))
from browser import ROBOTS_JS, chromium, wait_for  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("url")
p.add_argument("out")
p.add_argument("--robots", type=int, default=1)
p.add_argument("--judged", type=int, default=0)
p.add_argument("--timeout", type=float, default=60)
p.add_argument("--settle", type=float, default=0)
p.add_argument("--miss", action="store_true", help="after settling, wait (at most --timeout) for a task in flight predicted MISS")
p.add_argument("--width", type=int, default=1600)
p.add_argument("--height", type=int, default=1000)
a = p.parse_args()

driver = chromium(a.width, a.height)
try:
    driver.get(a.url)
    wait_for("robots on the map", lambda: len(driver.execute_script(ROBOTS_JS)) >= a.robots, a.timeout)
    judged = "const e = document.querySelector('#figures .fig[data-key=\"Judged\"] .v'); return e ? +e.textContent : 0;"
    wait_for("judged predictions", lambda: driver.execute_script(judged) >= a.judged, a.timeout)
    time.sleep(a.settle)
    if a.miss:
        miss = "return document.querySelectorAll('#tasks tbody tr.task[data-verdict=\"miss\"]').length;"
        try:
            wait_for("a task predicted MISS in flight", lambda: driver.execute_script(miss) > 0, a.timeout)
        except AssertionError as e:
            print(f"dashboard_screenshot: {e}; taking the picture anyway")
    driver.save_screenshot(a.out)
    print(f"dashboard_screenshot: {a.out} ({len(driver.execute_script(ROBOTS_JS))} robots)")
finally:
    driver.quit()
