"""Open a page in headless Chromium (Debian's ``chromium``) through the DevTools protocol on
``--remote-debugging-pipe`` and time its load: used by the report's browser tests
(tests/test_report.py, tests/test_report_views.py) and by ``bench_report.py --runs N``.

The time is from ``Page.navigate`` to ``Page.loadEventFired`` (the page parsed, its images
fetched; Chromium started beforehand, so its start-up is not counted)."""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import tempfile
import time


def load_in_chromium(url: str, timeout_s: float = 60.0) -> tuple[list[dict], dict]:
    """Open ``url`` in headless Chromium, controlled through --remote-debugging-pipe (fds 3, 4);
    return the console calls, exceptions and log entries, and facts about the page."""
    exe = shutil.which("chromium")
    cmd_r, cmd_w = os.pipe()
    ev_r, ev_w = os.pipe()
    profile = tempfile.mkdtemp(prefix="brakelab-chromium-")

    def child_fds() -> None:
        a, b = os.dup(cmd_r), os.dup(ev_w)
        os.dup2(a, 3)
        os.dup2(b, 4)

    proc = subprocess.Popen(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            "--remote-debugging-pipe",
            "about:blank",
        ],
        preexec_fn=child_fds,
        close_fds=False,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(cmd_r)
    os.close(ev_w)
    buf = b""
    events: list[dict] = []
    counter = iter(range(1, 1 << 30))

    def send(method: str, params: dict | None = None, session: str | None = None) -> int:
        i = next(counter)
        msg = {"id": i, "method": method, "params": params or {}, **({"sessionId": session} if session else {})}
        os.write(cmd_w, json.dumps(msg).encode() + b"\0")
        return i

    def wait_for(pred) -> dict:
        nonlocal buf
        end = time.monotonic() + timeout_s
        while True:
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "method" in msg:
                    events.append(msg)
                if pred(msg):
                    return msg
            ready, _, _ = select.select([ev_r], [], [], max(0.0, end - time.monotonic()))
            if not ready:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(ev_r, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            buf += chunk

    def call(method: str, params: dict | None = None, session: str | None = None) -> dict:
        i = send(method, params, session)
        return wait_for(lambda m: m.get("id") == i).get("result", {})

    try:
        target = call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for method in ("Runtime.enable", "Log.enable", "Page.enable"):
            call(method, session=session)
        started = time.monotonic()
        send("Page.navigate", {"url": url}, session)
        wait_for(lambda m: m.get("method") == "Page.loadEventFired")
        load_s = time.monotonic() - started  # navigation to the load event: parse, decode, lay out
        expr = (
            "JSON.stringify({images: Array.from(document.images).map(i => [i.complete, i.naturalWidth]),"
            " figures: document.querySelectorAll('figure img').length, title: document.title,"
            " tables: document.querySelectorAll('table').length})"
        )
        facts = json.loads(
            call("Runtime.evaluate", {"expression": expr, "returnByValue": True}, session)["result"]["value"]
        )
        facts["load_s"] = load_s
        problems = [
            e
            for e in events
            if e["method"] in ("Runtime.consoleAPICalled", "Runtime.exceptionThrown", "Log.entryAdded")
        ]
        return problems, facts
    finally:
        proc.kill()
        proc.wait()
        os.close(cmd_w)
        os.close(ev_r)
        shutil.rmtree(profile, ignore_errors=True)
