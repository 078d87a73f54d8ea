"""Load an HTML page in headless Chromium and report broken images and script errors.

Standard library only: the Chrome DevTools protocol over ``--remote-debugging-pipe`` (the browser
reads NUL-terminated JSON commands on fd 3 and writes replies and events on fd 4). The page is
loaded in a new target; errors are ``Runtime.exceptionThrown``, ``console.error``, ``Log.entryAdded``
at level error and ``Network.loadingFailed``; after the load event every ``<img>`` must be complete
with a naturalWidth > 0. Used by the sweep page's test and usable for any report (the demo's
``report.html``): ``check_page(path) -> PageReport``.
"""
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from typing import List

FLAGS = ["--headless", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--remote-debugging-pipe"]


@dataclass
class PageReport:
    url: str
    images: List[dict] = field(default_factory=list)     # {src, complete, naturalWidth}
    errors: List[str] = field(default_factory=list)      # script errors, console errors, failed loads
    title: str = ""

    @property
    def broken_images(self):
        return [i for i in self.images if not i["complete"] or not i["naturalWidth"]]

    @property
    def ok(self):
        return not self.errors and not self.broken_images


def chromium_binary():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    return None


class _Pipe:
    def __init__(self, proc, wfd, rfd):
        self.proc, self.wfd, self.rfd = proc, wfd, rfd
        self.buf = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.wfd, json.dumps(msg).encode() + b"\0")
        return self.next_id

    def _read(self, deadline):
        while b"\0" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no answer from chromium")
            r, _, _ = select.select([self.rfd], [], [], min(left, 0.5))
            if r:
                chunk = os.read(self.rfd, 1 << 16)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self.buf += chunk
        raw, self.buf = self.buf.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method, params=None, session=None, timeout=30.0):
        mid = self.send(method, params, session)
        deadline = time.monotonic() + timeout
        while True:
            m = self._read(deadline)
            if m.get("id") == mid:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, timeout=30.0):
        deadline = time.monotonic() + timeout
        for m in self.events:
            if m.get("method") == method:
                return m
        while True:
            m = self._read(deadline)
            self.events.append(m)
            if m.get("method") == method:
                return m


def check_page(path, timeout=60.0, settle=0.5, binary=None):
    """Load ``path`` (a file) in headless Chromium; returns a :class:`PageReport`. Every wait is bounded
    by ``timeout`` seconds. Raises FileNotFoundError when no chromium is installed."""
    binary = binary or chromium_binary()
    if not binary:
        raise FileNotFoundError("chromium is not installed (Debian: apt-get install chromium)")
    url = "file://" + os.path.abspath(path)
    profile = tempfile.mkdtemp(prefix="agsim-chromium-")
    to_child_r, to_child_w = os.pipe()
    from_child_r, from_child_w = os.pipe()

    def fds():  # in the child: our pipe ends become fds 3 and 4 (dup first: they may already be 3 or 4)
        a, b = os.dup(to_child_r), os.dup(from_child_w)
        os.dup2(a, 3)
        os.dup2(b, 4)

    args = [binary] + FLAGS + [f"--user-data-dir={profile}", "about:blank"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        args.insert(1, "--no-sandbox")  # Chromium refuses to run as root with its sandbox
    proc = subprocess.Popen(args, preexec_fn=fds, close_fds=False, stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(to_child_r)
    os.close(from_child_w)
    pipe = _Pipe(proc, to_child_w, from_child_r)
    rep = PageReport(url)
    try:
        target = pipe.call("Target.createTarget", {"url": "about:blank"}, timeout=timeout)["targetId"]
        sess = pipe.call("Target.attachToTarget", {"targetId": target, "flatten": True}, timeout=timeout)["sessionId"]
        for dom in ("Page", "Runtime", "Log", "Network"):
            pipe.call(f"{dom}.enable", session=sess, timeout=timeout)
        pipe.events.clear()
        pipe.call("Page.navigate", {"url": url}, session=sess, timeout=timeout)
        pipe.wait_event("Page.loadEventFired", timeout=timeout)
        time.sleep(settle)
        expr = ("JSON.stringify({title: document.title, images: Array.from(document.images).map(i => "
                "({src: i.getAttribute('src'), complete: i.complete, naturalWidth: i.naturalWidth}))})")
        val = pipe.call("Runtime.evaluate", {"expression": expr, "returnByValue": True}, session=sess,
                        timeout=timeout)["result"]["value"]
        got = json.loads(val)
        rep.title, rep.images = got["title"], got["images"]
        for m in pipe.events:
            meth, p = m.get("method"), m.get("params", {})
            if meth == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                rep.errors.append("script error: " + (d.get("exception", {}).get("description") or d.get("text", "")))
            elif meth == "Runtime.consoleAPICalled" and p.get("type") == "error":
                args = [str(a.get("value", a.get("description", ""))) for a in p.get("args", [])]
                rep.errors.append("console.error: " + " ".join(args))
            elif meth == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                e = p["entry"]
                rep.errors.append(f"log error: {e.get('text', '')} {e.get('url', '')}".strip())
            elif meth == "Network.loadingFailed" and not p.get("canceled"):
                rep.errors.append(f"load failed: {p.get('errorText', '')} ({p.get('type', '')})")
        try:
            pipe.call("Browser.close", timeout=5.0)
        except (RuntimeError, TimeoutError, OSError):
            pass
    finally:
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        os.close(to_child_w)
        os.close(from_child_r)
        shutil.rmtree(profile, ignore_errors=True)
    return rep


def main(argv=None):
    """python3 -m agsim_sweep.browser PAGE.html: exit 0 when the page loads clean, 1 otherwise."""
    import sys
    argv = sys.argv[1:] if argv is None else argv
    rep = check_page(argv[0])
    for i in rep.broken_images:
        print(f"broken image: {i['src']}")
    for e in rep.errors:
        print(e)
    print(f"{'OK' if rep.ok else 'FAIL'}: {rep.url} ({len(rep.images)} images)")
    return 0 if rep.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
