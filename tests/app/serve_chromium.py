#!/usr/bin/env python3
"""`orilla serve` in headless Chromium: the page shows frames, a real click (DevTools
Input.dispatchMouseEvent) on the panel's Pause button pauses the simulation, and a screenshot of
the page is taken once the frame has updated.

usage: serve_chromium.py ORILLA SCENE OUT_DIR   (exit 0: passed; 1: failed, with the reason)
Standard library only: a minimal WebSocket client speaks the DevTools protocol.
"""
import base64, json, math, os, shutil, socket, struct, subprocess, sys, tempfile, time, urllib.request


def fail(why):
    print("FAILED: " + why)
    sys.exit(1)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def get(url, timeout=10):
    with urllib.request.urlopen(url, timeout=timeout) as r:
        return r.status, dict(r.headers), r.read()


def wait_for(what, predicate, seconds=120):
    end = time.time() + seconds
    while time.time() < end:
        try:
            value = predicate()
            if value:
                return value
        except OSError:
            pass
        time.sleep(0.2)
    fail("timed out waiting for " + what)


class DevTools:
    """One page's DevTools WebSocket: text frames, masked from the client (RFC 6455)."""

    def __init__(self, ws_url):
        host_port, path = ws_url[len("ws://"):].split("/", 1)
        host, port = host_port.split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        reply = b""
        while b"\r\n\r\n" not in reply:
            reply += self.sock.recv(4096)
        if b" 101 " not in reply.split(b"\r\n")[0]:
            fail("DevTools refused the WebSocket: " + reply.split(b"\r\n")[0].decode())
        self.buffer = reply.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0

    def _recv_exact(self, n):
        while len(self.buffer) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                fail("DevTools closed the connection")
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def _send(self, text):
        data = text.encode()
        header = bytes([0x81])
        n = len(data)
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 65536:
            header += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _recv(self):
        message = b""
        while True:
            b0, b1 = self._recv_exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._recv_exact(8))[0]
            payload = self._recv_exact(n)
            if b0 & 0x0F in (0x1, 0x0):
                message += payload
                if b0 & 0x80:
                    return json.loads(message)

    def call(self, method, **params):
        self.next_id += 1
        self._send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            m = self._recv()
            if m.get("id") == self.next_id:
                if "error" in m:
                    fail(f"{method}: {m['error']}")
                return m.get("result", {})

    def evaluate(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return r.get("result", {}).get("value")


def frames_shown(page):  # 0 until the page has loaded and shown a frame
    return int(page.evaluate("document.body && document.body.dataset.frame || 0") or 0)


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    orilla, scene, out = sys.argv[1:]
    os.makedirs(out, exist_ok=True)
    port, devtools_port = free_port(), free_port()
    base = f"http://127.0.0.1:{port}"
    server = subprocess.Popen([orilla, "serve", scene, "--backend", "cpu", "--port", str(port), "--size", "960x640",
                               "--out", out], stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    profile = tempfile.mkdtemp(prefix="orilla_chromium_")
    browser = None
    try:
        wait_for("the server's first frame", lambda: get(base + "/frame.jpg?after=0")[0] == 200)
        browser = subprocess.Popen(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                    f"--user-data-dir={profile}", f"--remote-debugging-port={devtools_port}",
                                    "--window-size=1200,800", "about:blank"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                   env=dict(os.environ, TMPDIR=profile))  # its temporary files go with the profile
        targets = wait_for("Chromium's DevTools", lambda: [t for t in json.loads(
            get(f"http://127.0.0.1:{devtools_port}/json")[2]) if t.get("type") == "page"])
        page = DevTools(targets[0]["webSocketDebuggerUrl"])
        page.call("Page.enable")
        page.call("Page.navigate", url=base + "/")
        # Frames arrive: the page counts them in body.dataset.frame.
        wait_for("the page's frames", lambda: frames_shown(page) >= 2)
        wait_for("control", lambda: page.evaluate("document.getElementById('state').dataset.mode") == "controlling")
        # Between frames the page still has a size to map the pointer with: an input event in a
        # gap of size 0 is dropped (an <img> swapping its src read 0 in 65 of 701 samples here).
        page.evaluate("window.sizeSamples = 0; window.sizeZero = 0; window.sizeTimer = setInterval(() => {"
                      " ++window.sizeSamples; if (!document.getElementById('frame').width) ++window.sizeZero; }, 1)")
        time.sleep(1.0)
        samples, zero = page.evaluate("clearInterval(window.sizeTimer); [window.sizeSamples, window.sizeZero]")
        if zero:
            fail(f"the frame's size read 0 in {zero} of {samples} samples while frames arrived")
        status = json.loads(get(base + "/status")[2])
        if not status["playing"]:
            fail("the session does not play at the start")
        x0, y0, x1, y1 = status["widgets"]["Pause"]
        # Frame pixels to the page's CSS pixels, through the canvas's box and its size in pixels
        # (the frame's). The canvas keeps its size between frames; the check stays for a page that
        # has not drawn one yet (size 0: the scale null in JSON).
        def frame_box():
            box = json.loads(page.evaluate(
                "JSON.stringify((() => { const c = document.getElementById('frame');"
                " const r = c.getBoundingClientRect();"
                " return [r.left, r.top, r.width / c.width, r.height / c.height]; })())"))
            return box if all(isinstance(v, (int, float)) and math.isfinite(v) for v in box) else None
        left, top, sx, sy = wait_for("the frame's box", frame_box)
        cx, cy = left + 0.5 * (x0 + x1) * sx, top + 0.5 * (y0 + y1) * sy
        page.call("Input.dispatchMouseEvent", type="mouseMoved", x=cx, y=cy)
        page.call("Input.dispatchMouseEvent", type="mousePressed", x=cx, y=cy, button="left", clickCount=1)
        time.sleep(0.2)  # the page posts its input every 30 ms: press and release in their own posts
        page.call("Input.dispatchMouseEvent", type="mouseReleased", x=cx, y=cy, button="left", clickCount=1)
        wait_for("the click to pause the simulation", lambda: not json.loads(get(base + "/status")[2])["playing"])
        # The step under way when the pause came finishes; the page shows it a frame later.
        paused_step = wait_for("the last step's frame", lambda: (lambda st: st["step"] == st["simulation_step"]
                                                                and st["step"])(json.loads(get(base + "/status")[2])))
        # The page shows frames after the click (the panel now offers Play), then a screenshot.
        shown = frames_shown(page)
        wait_for("a frame after the click", lambda: frames_shown(page) > shown)
        shot = page.call("Page.captureScreenshot", format="png")["data"]
        with open(os.path.join(out, "page.png"), "wb") as f:
            f.write(base64.b64decode(shot))
        time.sleep(1.0)
        after = json.loads(get(base + "/status")[2])
        if after["step"] != paused_step:
            fail(f"the simulation steps while paused (step {paused_step}, then {after['step']}, "
                 f"playing {after['playing']}, message '{after['message']}')")
        print(f"passed: a click on Pause at ({cx:.0f}, {cy:.0f}) paused at step {paused_step}; "
              f"screenshot {os.path.join(out, 'page.png')}")
        return 0
    finally:
        if browser:
            browser.terminate()
            browser.wait(timeout=30)
        server.terminate()
        server.wait(timeout=30)
        shutil.rmtree(profile, ignore_errors=True)  # the browser's profile, one a run


if __name__ == "__main__":
    sys.exit(main())
