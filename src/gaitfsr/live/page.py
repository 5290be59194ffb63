"""The live page: a small HTTP server on 127.0.0.1 (``--http PORT``) and one HTML page.

``GET /`` is the page; ``GET /state.json?since=N`` returns the FSR curves, the status and
the steps from index N on, which the page polls (no external resources, no websocket).
The page draws three views on canvases:

- the toe-off states arriving on the FSR (thesis Fig. 9: x_nd across, v_nd up, the lower
  and upper limits of the current condition, each toe-off state as a dot, the newest ringed);
- M_L and M_U per step as a running plot (zero line: the step left the ExFSR below it);
- the latest step in large type: M_L, M_U, toe-off inside or outside, valid or why not.
"""

from __future__ import annotations

import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import parse_qs, urlparse

import numpy as np

from gaitfsr.errors import InputError
from gaitfsr.fsr.published.limits import FSRLimits
from gaitfsr.jsonio import to_json

#: x_nd range of the Fig. 9 view: behind the heel to ahead of the toe.
FSR_VIEW_X_ND = (-2.0, 0.5)


def limit_curves(limits: FSRLimits, n: int = 60) -> dict[str, list[float]]:
    """The lower and upper limits sampled over :data:`FSR_VIEW_X_ND` (for the page)."""
    x = np.linspace(*FSR_VIEW_X_ND, n)
    return {
        "x": [float(v) for v in x],
        "lower": [float(v) for v in np.asarray(limits.lower.value(x), dtype=float)],
        "upper": [float(v) for v in np.asarray(limits.upper.value(x), dtype=float)],
    }


class LiveState:
    """What the page shows; updated by the live loop, read by the HTTP threads."""

    def __init__(self, title: str) -> None:
        self._lock = threading.Lock()
        self._steps: list[dict[str, Any]] = []
        self._meta: dict[str, Any] = {"title": title, "fsr": None, "fsr_source": ""}
        self._status: dict[str, Any] = {"state": "waiting for the stream"}

    def set_fsr(self, limits: FSRLimits, condition: dict[str, Any]) -> None:
        with self._lock:
            self._meta["fsr"] = limit_curves(limits)
            self._meta["fsr_source"] = limits.source
            self._meta["condition"] = condition

    def add_step(self, row: dict[str, Any]) -> None:
        with self._lock:
            self._steps.append(row)

    def set_status(self, **values: Any) -> None:
        with self._lock:
            self._status.update(values)

    def snapshot(self, since: int) -> str:
        with self._lock:
            return to_json(
                {
                    "meta": self._meta,
                    "status": self._status,
                    "n_steps": len(self._steps),
                    "since": since,
                    "steps": self._steps[since:],
                }
            )


class _Handler(BaseHTTPRequestHandler):
    state: LiveState

    def do_GET(self) -> None:
        url = urlparse(self.path)
        if url.path in ("/", "/index.html"):
            self._send(PAGE.encode(), "text/html; charset=utf-8")
        elif url.path == "/state.json":
            try:
                since = max(0, int(parse_qs(url.query).get("since", ["0"])[0]))
            except ValueError:
                since = 0
            self._send(self.state.snapshot(since).encode(), "application/json")
        else:
            self.send_error(404)

    def _send(self, body: bytes, kind: str) -> None:
        self.send_response(200)
        self.send_header("Content-Type", kind)
        self.send_header("Cache-Control", "no-store")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format: str, *args: Any) -> None:
        return  # quiet: stdout carries the JSON lines


class LivePage:
    """The server; ``start()`` runs it in a daemon thread, ``close()`` stops it."""

    def __init__(self, state: LiveState, port: int, host: str = "127.0.0.1") -> None:
        handler = type("Handler", (_Handler,), {"state": state})
        try:
            self.server = ThreadingHTTPServer((host, port), handler)
        except OSError as exc:
            raise InputError(
                f"--http {port} on {host}: cannot listen there ({exc.strerror}); choose "
                "another port (0: any free one)"
            ) from exc
        self.server.daemon_threads = True
        self._thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        host, port = self.server.server_address[:2]
        name = host.decode() if isinstance(host, bytes) else str(host)
        return f"http://{name}:{port}/"

    def start(self) -> LivePage:
        self._thread.start()
        return self

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>gaitfsr live</title>
<link rel="icon" href="data:,">
<style>
body { font-family: system-ui, sans-serif; margin: 0; background: #111; color: #eee; }
header { padding: 8px 16px; background: #222; display: flex; gap: 24px; align-items: baseline; }
header h1 { font-size: 18px; margin: 0; }
#status { color: #aaa; font-size: 14px; }
main { display: grid; grid-template-columns: 1fr 1fr; gap: 12px; padding: 12px; }
section { background: #1b1b1b; border-radius: 6px; padding: 8px; }
h2 { font-size: 14px; margin: 0 0 6px 0; color: #bbb; font-weight: normal; }
canvas { width: 100%; height: 320px; background: #fff; border-radius: 4px; }
#latest { grid-column: 1 / span 2; display: flex; flex-wrap: wrap; gap: 40px;
          align-items: center; }
.big { font-size: 72px; font-weight: bold; font-variant-numeric: tabular-nums; }
.label { font-size: 20px; color: #aaa; }
.ok { color: #6c6; } .bad { color: #f66; } .warn { color: #fc6; }
#reason { font-size: 22px; }
</style></head>
<body>
<header><h1>gaitfsr live</h1><span id="status">connecting...</span>
<span id="count" data-steps="0">0 steps</span></header>
<main>
<section id="latest" aria-live="polite">
  <div><div class="label">step</div><div class="big" id="l-step">-</div></div>
  <div><div class="label">M_L</div><div class="big" id="l-ml">-</div></div>
  <div><div class="label">M_U</div><div class="big" id="l-mu">-</div></div>
  <div><div class="label">toe-off</div><div class="big" id="l-in">-</div></div>
  <div><div class="label">b_min (m)</div><div class="big" id="l-b">-</div></div>
  <div id="reason"></div>
</section>
<section><h2>Toe-off states on the FSR (Fig. 9): x_nd across, v_nd up</h2>
<canvas id="fsr" width="640" height="320"></canvas></section>
<section><h2>M_L (blue) and M_U (orange) per step; below 0: outside the ExFSR</h2>
<canvas id="margins" width="640" height="320"></canvas></section>
</main>
<script>
"use strict";
let steps = [];
let meta = null;
const fmt = (v, d) => (v === null || v === undefined) ? "-" : Number(v).toFixed(d);

function axes(ctx, w, h, xr, yr, xl, yl, xticks) {
  const pad = 48;
  const X = x => pad + (x - xr[0]) / (xr[1] - xr[0]) * (w - 2 * pad);
  const Y = y => h - pad - (y - yr[0]) / (yr[1] - yr[0]) * (h - 2 * pad);
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.fillStyle = "#333";
  ctx.strokeRect(pad, pad, w - 2 * pad, h - 2 * pad);
  ctx.font = "12px sans-serif";
  ctx.fillText(xl, w / 2 - 20, h - 8);
  ctx.save(); ctx.translate(12, h / 2); ctx.rotate(-Math.PI / 2); ctx.fillText(yl, -30, 0);
  ctx.restore();
  for (const xv of xticks) ctx.fillText(String(xv), X(xv) - 8, h - pad + 14);
  for (let k = 0; k <= 4; k++) {
    const yv = yr[0] + k * (yr[1] - yr[0]) / 4;
    ctx.fillText(yv.toFixed(2), 16, Y(yv) + 4);
  }
  ctx.save();  // everything drawn next stays inside the plot area
  ctx.beginPath(); ctx.rect(pad, pad, w - 2 * pad, h - 2 * pad); ctx.clip();
  return [X, Y];
}

function drawFsr() {
  const c = document.getElementById("fsr"), ctx = c.getContext("2d");
  const [X, Y] = axes(ctx, c.width, c.height, [-2.0, 0.5], [-0.2, 0.8], "x_nd", "v_nd",
                      [-2, -1.5, -1, -0.5, 0, 0.5]);
  if (meta && meta.fsr) {
    const f = meta.fsr;
    ctx.fillStyle = "rgba(60,140,220,0.15)";
    ctx.beginPath();
    f.x.forEach((x, i) => i ? ctx.lineTo(X(x), Y(f.lower[i])) : ctx.moveTo(X(x), Y(f.lower[i])));
    for (let i = f.x.length - 1; i >= 0; i--) ctx.lineTo(X(f.x[i]), Y(f.upper[i]));
    ctx.closePath(); ctx.fill();
    for (const [key, col] of [["lower", "#1f77b4"], ["upper", "#ff7f0e"]]) {
      ctx.strokeStyle = col; ctx.lineWidth = 2; ctx.beginPath();
      f.x.forEach((x, i) => i ? ctx.lineTo(X(x), Y(f[key][i])) : ctx.moveTo(X(x), Y(f[key][i])));
      ctx.stroke();
    }
  }
  steps.forEach((s, i) => {
    if (s.toe_off_x_nd === null || s.toe_off_v_nd === null) return;
    ctx.fillStyle = !s.valid ? "#aaa" : (s.toe_off_inside_fsr ? "#2a2" : "#d22");
    ctx.beginPath(); ctx.arc(X(s.toe_off_x_nd), Y(s.toe_off_v_nd), 4, 0, 2 * Math.PI); ctx.fill();
    if (i === steps.length - 1) {
      ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath();
      ctx.arc(X(s.toe_off_x_nd), Y(s.toe_off_v_nd), 9, 0, 2 * Math.PI); ctx.stroke();
    }
  });
  ctx.restore();
}

function drawMargins() {
  const c = document.getElementById("margins"), ctx = c.getContext("2d");
  const shown = steps.slice(-60);
  const vals = shown.flatMap(s => [s.M_L, s.M_U]).filter(v => v !== null);
  const lo = Math.min(-0.1, ...vals), hi = Math.max(0.3, ...vals);
  const first = shown.length ? shown[0].step : 0;
  const span = Math.max(10, shown.length);
  const ticks = [0, 1, 2, 3, 4, 5].map(k => first + Math.round(k * span / 5));
  const [X, Y] = axes(ctx, c.width, c.height, [first, first + span],
                      [lo, hi], "step", "distance (nd)", ticks);
  ctx.strokeStyle = "#444"; ctx.setLineDash([4, 4]); ctx.beginPath();
  ctx.moveTo(X(first), Y(0)); ctx.lineTo(X(first + span), Y(0));
  ctx.stroke(); ctx.setLineDash([]);
  for (const [key, col] of [["M_L", "#1f77b4"], ["M_U", "#ff7f0e"]]) {
    ctx.strokeStyle = col; ctx.fillStyle = col; ctx.lineWidth = 2; ctx.beginPath();
    let on = false;
    shown.forEach(s => {
      if (s[key] === null || !s.valid) { on = false; return; }
      on ? ctx.lineTo(X(s.step), Y(s[key])) : ctx.moveTo(X(s.step), Y(s[key]));
      on = true;
    });
    ctx.stroke();
    shown.forEach(s => {
      if (s[key] === null || !s.valid) return;
      ctx.beginPath(); ctx.arc(X(s.step), Y(s[key]), 3, 0, 2 * Math.PI); ctx.fill();
    });
  }
  ctx.restore();
}

function showLatest() {
  if (!steps.length) return;
  const s = steps[steps.length - 1];
  document.getElementById("l-step").textContent = s.step;
  const ml = document.getElementById("l-ml"), mu = document.getElementById("l-mu");
  ml.textContent = fmt(s.M_L, 2); mu.textContent = fmt(s.M_U, 2);
  ml.className = "big " + (s.M_L === null ? "" : (s.M_L < 0 ? "bad" : "ok"));
  mu.className = "big " + (s.M_U === null ? "" : (s.M_U < 0 ? "bad" : "ok"));
  const inside = document.getElementById("l-in");
  inside.textContent = s.toe_off_inside_fsr === null ? "-"
    : (s.toe_off_inside_fsr ? "inside" : "outside");
  inside.className = "big " + (s.toe_off_inside_fsr ? "ok" : "warn");
  document.getElementById("l-b").textContent = fmt(s.b_min_m, 3);
  const r = document.getElementById("reason");
  r.textContent = s.valid ? "valid" : "invalid: " + s.reason;
  r.className = s.valid ? "ok" : "bad";
}

async function poll() {
  try {
    const res = await fetch("state.json?since=" + steps.length, {cache: "no-store"});
    const data = await res.json();
    meta = data.meta;
    if (data.since === steps.length) steps = steps.concat(data.steps);
    const st = data.status || {};
    document.getElementById("status").textContent =
      (st.state || "") + (meta && meta.fsr_source ? " | FSR: " + meta.fsr_source : "");
    const count = document.getElementById("count");
    count.textContent = steps.length + " steps";
    count.dataset.steps = String(steps.length);
    drawFsr(); drawMargins(); showLatest();
  } catch (e) {
    document.getElementById("status").textContent = "live process not reachable";
  }
  setTimeout(poll, 250);
}
drawFsr(); drawMargins(); poll();
</script>
</body></html>
"""
