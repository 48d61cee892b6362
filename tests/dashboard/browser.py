"""Headless Chromium for the dashboard's browser test and screenshot (Debian's chromium,
chromium-driver and python3-selenium; run with /usr/bin/python3)."""
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service


def chromium(width=1600, height=1000):
    """A headless Chromium driven by Selenium, window `width` x `height` CSS pixels."""
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", "--force-device-scale-factor=1",
                f"--window-size={width},{height}"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    # The page's viewport exactly width x height (the window's frame would take some).
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
    return driver


def wait_for(what, condition, timeout_s, poll_s=0.05):
    """Calls `condition` until it returns something truthy (returned), at most `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        last = condition()
        if last:
            return last
        time.sleep(poll_s)
    raise AssertionError(f"{what}: not within {timeout_s} s (last: {last!r})")


# The robots drawn on the map: id -> (x, y, risk), from the SVG's data attributes.
ROBOTS_JS = """
const out = {};
for (const g of document.querySelectorAll('#map g.robot')) {
  out[g.dataset.robot] = [parseFloat(g.dataset.x), parseFloat(g.dataset.y), g.dataset.risk];
}
return out;"""

# The rows of the tasks table: task id -> [robot, verdict, risk].
TASKS_JS = """
const out = {};
for (const tr of document.querySelectorAll('#tasks tbody tr.task')) {
  out[tr.dataset.task] = [tr.dataset.robot, tr.dataset.verdict, tr.dataset.risk];
}
return out;"""

# The page's clock (Unix ms) when it looked, and the tasks the table shows as predicted MISS.
MISS_ROWS_JS = """
return [Date.now(), [...document.querySelectorAll('#tasks tbody tr.task[data-verdict="miss"]')].map(tr => tr.dataset.task)];"""
