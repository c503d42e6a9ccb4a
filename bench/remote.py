#!/usr/bin/python3
"""Benchmark: the web remote of `voxwall view --remote` on the hiperwall preset (50 tiles, a
1280-px window), a 128^3 Shepp-Logan phantom, each renderer given (default: cpu gl).

- Latency from a POST to the first frame that shows it: the server's receipt to the loop taking
  the change (the log's queuedMs) plus the loop taking it to the end of the frame that draws it
  (the log's `remote` and `frame` lines of the same frame). 12 POSTs of alternating rotations,
  1.5 s apart (the wall refines in between).
- Pictures a second the page gets while the view moves: a WebSocket client drags (a move every
  20 ms for 5 s) and counts the JPEG messages it receives, beside the frames the wall drew.

    bench/remote.py [workdir] [renderers...]      (VOXWALL=build/voxwall, under its own Xvfb)
"""
import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "support"))
from xvfb import start_xvfb  # noqa: E402

WORK = sys.argv[1] if len(sys.argv) > 1 else "/tmp/voxwall-bench-remote"
RENDERERS = sys.argv[2:] or ["cpu", "gl"]
EXE = os.environ.get("VOXWALL", os.path.join(os.path.dirname(__file__), "..", "build", "voxwall"))
TOKEN = "bench-token-0123456789abcdef"


def api(port, path, data=None):
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path),
                                 data=None if data is None else json.dumps(data).encode())
    req.add_header("Authorization", "Bearer " + TOKEN)
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def wait(port, pred, timeout=300):
    end = time.time() + timeout
    while time.time() < end:
        try:
            s = api(port, "/api/state")
            if "view" in s and pred(s):
                return s
        except OSError:
            pass
        time.sleep(0.05)
    raise SystemExit("timed out")


class WebSocket:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall(("GET /ws?token=%s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
                        "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                        "Sec-WebSocket-Version: 13\r\n\r\n" % (TOKEN, port, key)).encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self.s.recv(4096)
        self.buf = self.buf.split(b"\r\n\r\n", 1)[1]
        self.s.setblocking(False)

    def send(self, obj):
        data, mask = json.dumps(obj).encode(), os.urandom(4)
        head = bytes([0x81]) + (bytes([0x80 | len(data)]) if len(data) < 126 else
                                bytes([0x80 | 126]) + struct.pack(">H", len(data)))
        self.s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def pictures(self):
        """Binary messages received since the last call."""
        try:
            while True:
                chunk = self.s.recv(1 << 20)
                if not chunk:
                    break
                self.buf += chunk
        except BlockingIOError:
            pass
        n = 0
        while len(self.buf) >= 2:
            op, ln, off = self.buf[0] & 15, self.buf[1] & 127, 2
            if ln == 126:
                if len(self.buf) < 4:
                    break
                ln, off = struct.unpack(">H", self.buf[2:4])[0], 4
            elif ln == 127:
                if len(self.buf) < 10:
                    break
                ln, off = struct.unpack(">Q", self.buf[2:10])[0], 10
            if len(self.buf) < off + ln:
                break
            n += op == 2
            self.buf = self.buf[off + ln:]
        return n


def run(renderer, display):
    port = 20000 + os.getpid() % 10000
    log = "%s/log-%s.jsonl" % (WORK, renderer)
    with open(WORK + "/token", "w") as f:
        f.write(TOKEN)
    env = dict(os.environ, DISPLAY=display, LP_NUM_THREADS=os.environ.get("LP_NUM_THREADS", "1"))
    v = subprocess.Popen([EXE, "view", WORK + "/store", "--wall", "hiperwall", "--budget", "64k",
                          "--refine-ms", "40", "--renderer", renderer, "--remote", str(port),
                          "--remote-token-file", WORK + "/token", "--log", log],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait(port, lambda s: s["idle"])
        for i in range(12):
            api(port, "/api/state", {"rotate": [0, 20 if i % 2 else -20, 0]})
            time.sleep(1.5)
        wait(port, lambda s: s["refined"])
        ws = WebSocket(port)
        time.sleep(0.5)
        ws.pictures()
        f0 = api(port, "/api/state")["frame"]
        ws.send({"input": [{"kind": "press", "pos": [0.5, 0.5]}]})
        t0, k = time.time(), 0
        got = 0
        while time.time() - t0 < 5:
            k += 1
            ws.send({"input": [{"kind": "move", "pos": [0.5 + 0.3 * ((k % 100) / 100), 0.5]}]})
            time.sleep(0.02)
            got += ws.pictures()
        dt = time.time() - t0
        f1 = api(port, "/api/state")["frame"]
        ws.send({"input": [{"kind": "release", "pos": [0.5, 0.5]}]})
        fps = api(port, "/api/state")["fps"]
    finally:
        v.terminate()
        v.wait()
    events = [json.loads(x) for x in open(log)]
    frames = {e["frame"]: e for e in events if e["event"] == "frame"}
    lat = []
    for e in events:
        if e["event"] == "remote" and e["id"] <= 12 and e["frame"] in frames:  # the POSTs
            lat.append(e["queuedMs"] + frames[e["frame"]]["t"] - e["t"])
    lat.sort()
    # The baseline: what the wall's frame that draws a change takes by itself (the log's ms).
    drawn = sorted(frames[e["frame"]]["ms"] for e in events
                   if e["event"] == "remote" and e["id"] <= 12 and e["frame"] in frames)
    return {"frame_ms": drawn[len(drawn) // 2], "renderer": renderer, "latency_median_ms": lat[len(lat) // 2],
            "latency_max_ms": lat[-1], "n": len(lat), "pictures_per_s": got / dt,
            "presented_per_s": (f1 - f0) / dt, "hud_fps": fps}


def main():
    os.makedirs(WORK, exist_ok=True)
    subprocess.run([EXE, "synth", WORK + "/p.nii", "--dims", "128,128,128", "--kind",
                    "shepp-logan", "--force", "--no-progress"], check=True,
                   stdout=subprocess.DEVNULL)
    subprocess.run([EXE, "convert", WORK + "/p.nii", WORK + "/store", "--depth", "3", "--levels",
                    "3", "--force", "--no-progress"], check=True, stdout=subprocess.DEVNULL)
    x, display = start_xvfb("1920x1080x24")
    try:
        print("load: " + open("/proc/loadavg").read().strip())
        print("| renderer | POST → frame, median ms | max ms | POSTs | that frame alone, median ms "
              "| ratio | pictures/s to the page while dragging | loop frames/s (presented) |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in RENDERERS:
            m = run(r, display)
            print("| %s | %.0f | %.0f | %d | %.0f | %.2f | %.1f | %.1f |" % (
                r, m["latency_median_ms"], m["latency_max_ms"], m["n"], m["frame_ms"],
                m["latency_median_ms"] / m["frame_ms"], m["pictures_per_s"],
                m["presented_per_s"]))
    finally:
        x.terminate()


if __name__ == "__main__":
    main()
