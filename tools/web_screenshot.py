"""Screenshot of a page in headless Chromium through the DevTools protocol (evidence that a recording
renders in Rerun's web viewer).  Needs Debian's ``chromium`` (not part of the lock: apt-get install chromium).

    .venv/bin/rerun --serve-web reports/recordings/v0.5_T0.24.rrd --web-viewer-port 9090 --renderer webgl &
    python tools/web_screenshot.py "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A9876%2Fproxy" \
        reports/screenshots/rerun_web_viewer.png 40

Chromium runs with software WebGL (SwiftShader) and no background networking; the shot is taken after
``wait`` seconds (the viewer compiles its WebAssembly first).
"""

import asyncio
import base64
import json
import subprocess
import sys
import time
import urllib.request

import websockets


def screenshot(url: str, out: str, wait: float) -> None:
    """Load ``url`` in headless Chromium and write a PNG screenshot to ``out`` after ``wait`` seconds."""
    proc = subprocess.Popen(
        [
            "chromium",
            "--headless",
            "--no-sandbox",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--disable-quic",
            "--user-data-dir=/tmp/chr2",
            "--use-gl=angle",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--window-size=1600,900",
            "--remote-debugging-port=9222",
            "about:blank",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(50):
            try:
                targets = json.load(urllib.request.urlopen("http://127.0.0.1:9222/json"))
                break
            except Exception:
                time.sleep(0.2)
        ws_url = [t for t in targets if t["type"] == "page"][0]["webSocketDebuggerUrl"]

        async def main():
            async with websockets.connect(ws_url, max_size=50_000_000) as ws:
                n = 0

                async def call(method, **params):
                    nonlocal n
                    n += 1
                    await ws.send(json.dumps({"id": n, "method": method, "params": params}))
                    while True:
                        msg = json.loads(await ws.recv())
                        if msg.get("id") == n:
                            return msg

                await call("Page.enable")
                await call("Page.navigate", url=url)
                await asyncio.sleep(wait)
                shot = await call("Page.captureScreenshot", format="png")
                open(out, "wb").write(base64.b64decode(shot["result"]["data"]))

        asyncio.run(main())
    finally:
        proc.kill()


if __name__ == "__main__":
    screenshot(sys.argv[1], sys.argv[2], float(sys.argv[3]))
