"""A headless Chromium driven over the Chrome DevTools Protocol on a pipe, for the tests of the
HTML views (``skidsteer.figures.html_view``).

``--remote-debugging-pipe`` makes Chromium read protocol commands from file descriptor 3 and
write answers and events to 4, each a JSON object ended by a NUL byte: the standard library
drives it, with no driver package and no version to match (the protocol is the browser's
own). Mouse events are real input events (``Input.dispatchMouseEvent``: hit testing,
``mouseover``), console messages, exceptions and every network request the page makes are
recorded from the protocol's events.

Debian's ``chromium`` package: ``apt-get install -y --no-install-recommends chromium``.
"""

from __future__ import annotations

import fcntl
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

#: flags for a root user in a container: no sandbox, no GPU, nothing fetched by the browser itself
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--disable-extensions", "--disable-default-apps", "--mute-audio",
         "--window-size=1500,1100", "--remote-debugging-pipe")


def find_chromium() -> str | None:
    """The Chromium executable (``chromium``, ``chromium-browser``, ``google-chrome``), or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


class Browser:
    """One headless Chromium; ``open(path)`` loads a file in a fresh tab (a ``Page``)."""

    def __init__(self, exe: str, timeout_s: float = 30.0):
        self.timeout_s = timeout_s
        self.profile = tempfile.mkdtemp(prefix="skidsteer-chromium-")  # a fresh --user-data-dir
        to_child_r, self._w = os.pipe()
        self._r, from_child_w = os.pipe()
        # the child's fds 3 and 4 are dup2'ed from copies above any fd the child could already use
        hi_r, hi_w = fcntl.fcntl(to_child_r, fcntl.F_DUPFD, 100), fcntl.fcntl(from_child_w, fcntl.F_DUPFD, 100)

        def fds() -> None:
            os.dup2(hi_r, 3)
            os.dup2(hi_w, 4)

        self.proc = subprocess.Popen([exe, *FLAGS, f"--user-data-dir={self.profile}", "about:blank"], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, pass_fds=(3, 4), preexec_fn=fds)
        for fd in (to_child_r, from_child_w, hi_r, hi_w):
            os.close(fd)
        self._next = 0
        self._answers: dict[int, Any] = {}
        self._events: "queue.Queue[dict]" = queue.Queue()
        self._lock = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()
        self.version = self.send("Browser.getVersion")["product"]

    def _read(self) -> None:
        buf = b""
        with os.fdopen(self._r, "rb", buffering=0) as fh:
            while True:
                chunk = fh.read(65536)
                if not chunk:
                    break
                buf += chunk
                while b"\0" in buf:
                    msg, buf = buf.split(b"\0", 1)
                    m = json.loads(msg)
                    if "id" in m:
                        with self._lock:
                            self._answers[m["id"]] = m
                            self._lock.notify_all()
                    else:
                        self._events.put(m)

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> Any:
        """Send one command and wait for its answer (its ``result``)."""
        self._next += 1
        k = self._next
        msg = {"id": k, "method": method, "params": params or {}} | ({"sessionId": session} if session else {})
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + self.timeout_s
        with self._lock:
            while k not in self._answers:
                if not self._lock.wait(timeout=max(0.0, end - time.monotonic())) and time.monotonic() >= end:
                    raise TimeoutError(f"chromium did not answer {method} in {self.timeout_s} s")
            m = self._answers.pop(k)
        if "error" in m:
            raise RuntimeError(f"{method}: {m['error']}")
        return m.get("result", {})

    def events(self) -> list[dict]:
        """The events received since the last call."""
        out = []
        while True:
            try:
                out.append(self._events.get_nowait())
            except queue.Empty:
                return out

    def open(self, path: str | Path) -> "Page":
        """Load ``path`` in a new tab and wait for its load event."""
        return Page(self, Path(path).resolve().as_uri())

    def close(self) -> None:
        """End the browser (this process only) and remove its profile."""
        try:
            self.send("Browser.close")
            self.proc.wait(timeout=10)
        except Exception:  # noqa: BLE001 - a browser that does not close is ended
            self.proc.kill()
            self.proc.wait(timeout=10)
        os.close(self._w)
        shutil.rmtree(self.profile, ignore_errors=True)


class Page:
    """One tab: the messages and requests it produced, script evaluation, mouse input."""

    def __init__(self, browser: Browser, url: str):
        self.b, self.url = browser, url
        self.target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = browser.send("Target.attachToTarget", {"targetId": self.target, "flatten": True})["sessionId"]
        for m in ("Runtime.enable", "Log.enable", "Network.enable", "Page.enable"):
            self.send(m)
        self.console: list[str] = []  # console errors and warnings, exceptions, log entries of level error/warning
        self.requests: list[str] = []  # every URL the page requested
        self._loaded = False
        self.send("Page.navigate", {"url": url})
        end = time.monotonic() + browser.timeout_s
        while not self._loaded:
            if time.monotonic() > end:
                raise TimeoutError(f"{url} did not load in {browser.timeout_s} s")
            time.sleep(0.02)
            self.drain()

    def send(self, method: str, params: dict | None = None) -> Any:
        """A command to this tab."""
        return self.b.send(method, params, self.session)

    def drain(self) -> None:
        """Record the events received (console, exceptions, requests, load)."""
        for e in self.b.events():
            if e.get("sessionId") != self.session:
                continue
            m, p = e["method"], e.get("params", {})
            if m == "Page.loadEventFired":
                self._loaded = True
            elif m == "Network.requestWillBeSent":
                self.requests.append(p["request"]["url"])
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "warning", "assert"):
                self.console.append(f"console.{p['type']}: " + " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                self.console.append(f"exception: {d.get('text')} {d.get('exception', {}).get('description', '')}")
            elif m == "Log.entryAdded" and p["entry"].get("level") in ("error", "warning"):
                self.console.append(f"log {p['entry']['level']}: {p['entry'].get('text')}")

    def js(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page (JSON-serialisable)."""
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression[:80]}...: {r['exceptionDetails'].get('exception', {}).get('description')}")
        self.drain()
        return r["result"].get("value")

    def move_mouse(self, x: float, y: float) -> None:
        """A real mouse move to viewport point (x, y) [CSS px]: the browser hit-tests it."""
        self.send("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": float(x), "y": float(y)})
        self.drain()

    def close(self) -> None:
        """Close the tab."""
        self.b.send("Target.closeTarget", {"targetId": self.target})
