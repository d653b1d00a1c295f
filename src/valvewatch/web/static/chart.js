"use strict";
// A small canvas chart for min/max-decimated time series (written for valvewatch, MIT).
// Each series has, per pixel column, the least and the greatest value: where they differ
// the envelope is shaded, so a one-window spike shows at any zoom, and a series that
// also has each column's mean draws it as the line inside, so a fast-moving signal shows
// its level and not a solid band. Drag to select a time span (onZoom(t0, t1) is called);
// double-click calls onReset(). Times are Unix s, labelled in the page's zone (VW.when).
class VWChart {
  constructor(box, opts) {
    this.box = box;
    this.canvas = box.querySelector("canvas");
    this.readout = box.querySelector(".readout");
    this.opts = opts || {};
    this.data = null;
    this.drag = null;
    this.m = { l: 62, r: 12, t: 22, b: 26 };
    const c = this.canvas;
    c.addEventListener("mousedown", (e) => { this.drag = { x0: this.px(e), x1: this.px(e) }; });
    c.addEventListener("mousemove", (e) => this.hover(e));
    c.addEventListener("mouseleave", () => { if (this.readout) this.readout.textContent = ""; });
    window.addEventListener("mouseup", () => this.endDrag());
    c.addEventListener("dblclick", () => this.opts.onReset && this.opts.onReset());
    new ResizeObserver(() => this.draw()).observe(box);
  }

  px(e) { const r = this.canvas.getBoundingClientRect(); return e.clientX - r.left; }

  // data: {x0, x1, t: [...], series: [{label, color, dash, min: [...], max: [...]}], marks: [bool],
  //        message: text shown in the plot when t is empty, band: [t0, t1] shaded behind}
  // opts.timeTitle names the time axis (default: "time, " and the zone).
  setData(data) { this.data = data; this.draw(); }

  xOf(t) { const d = this.data, w = this.w - this.m.l - this.m.r; return this.m.l + (t - d.x0) / (d.x1 - d.x0) * w; }
  tOf(x) { const d = this.data, w = this.w - this.m.l - this.m.r; return d.x0 + (x - this.m.l) / w * (d.x1 - d.x0); }
  yOf(v) { const h = this.h - this.m.t - this.m.b; return this.m.t + (1 - (v - this.y0) / (this.y1 - this.y0)) * h; }

  yRange() {
    let lo = Infinity, hi = -Infinity;
    for (const s of this.data.series) {
      for (const a of [s.min, s.max]) for (const v of a) if (v !== null) { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (this.opts.zero && lo > 0) lo = 0;
    if (hi - lo < 1e-12) { lo -= 1; hi += 1; }
    const pad = (hi - lo) * 0.06;
    this.y0 = this.opts.zero && lo === 0 ? 0 : lo - pad;
    this.y1 = hi + pad;
  }

  static niceStep(span, n) {
    const raw = span / n, p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const k of [1, 2, 2.5, 5, 10]) if (k * p >= raw) return k * p;
    return 10 * p;
  }

  static timeStep(span) {
    const steps = [1, 5, 15, 30, 60, 300, 900, 1800, 3600, 7200, 21600, 43200, 86400, 172800, 604800, 2592000];
    for (const s of steps) if (span / s <= 7) return s;
    return 2592000 * Math.ceil(span / 2592000 / 7);
  }

  static timeLabel(t, step) {
    const tz = document.body.dataset.tz || undefined;
    const opts = step >= 86400 ? { month: "2-digit", day: "2-digit" }
      : { hour: "2-digit", minute: "2-digit", second: step >= 60 ? undefined : "2-digit" };
    try {
      const p = Object.fromEntries(new Intl.DateTimeFormat("en-GB", { timeZone: tz, hourCycle: "h23", ...opts })
        .formatToParts(new Date(t * 1000)).map((x) => [x.type, x.value]));
      if (step >= 86400) return p.month + "-" + p.day;
      return p.hour + ":" + p.minute + (step >= 60 ? "" : ":" + p.second);
    } catch (e) {
      const iso = new Date(t * 1000).toISOString();
      return step >= 86400 ? iso.slice(5, 10) : step >= 60 ? iso.slice(11, 16) : iso.slice(11, 19);
    }
  }

  // The zone the time axis is labelled in ("CET"), written in the plot's corner.
  static zoneName() {
    try {
      const p = new Intl.DateTimeFormat("en-GB", { timeZone: document.body.dataset.tz || undefined,
        timeZoneName: "short" }).formatToParts(new Date());
      return (p.find((x) => x.type === "timeZoneName") || {}).value || "";
    } catch (e) { return "UTC"; }
  }

  axes(g) {
    const { l, r, t, b } = this.m, W = this.w, H = this.h, d = this.data;
    g.strokeStyle = "#e3e7ec"; g.fillStyle = "#5b6470"; g.lineWidth = 1;
    g.font = "11px 'DejaVu Sans', sans-serif";
    const ys = VWChart.niceStep(this.y1 - this.y0, 5);
    g.textAlign = "right"; g.textBaseline = "middle";
    for (let v = Math.ceil(this.y0 / ys) * ys; v <= this.y1; v += ys) {
      const y = Math.round(this.yOf(v)) + 0.5;
      g.beginPath(); g.moveTo(l, y); g.lineTo(W - r, y); g.stroke();
      g.fillText(Number(v.toPrecision(4)).toString(), l - 5, y);
    }
    const ts = VWChart.timeStep(d.x1 - d.x0);
    g.textAlign = "center"; g.textBaseline = "top";
    for (let x = Math.ceil(d.x0 / ts) * ts; x < d.x1; x += ts) {
      const px = Math.round(this.xOf(x)) + 0.5;
      g.beginPath(); g.moveTo(px, t); g.lineTo(px, H - b); g.stroke();
      const text = VWChart.timeLabel(x, ts), half = g.measureText(text).width / 2;
      g.fillText(text, Math.min(Math.max(px, half + 2), W - half - 2), H - b + 5);
    }
    g.strokeStyle = "#9aa4af"; g.strokeRect(l + 0.5, t + 0.5, W - l - r - 1, H - t - b - 1);
    g.fillStyle = "#5b6470"; g.textAlign = "right"; g.textBaseline = "top";
    g.fillText(this.opts.timeTitle || "time, " + VWChart.zoneName(), W - r - 4, t + 3);
    g.textAlign = "left"; g.textBaseline = "middle";
    for (const [lx, y, s] of this.legend(g)) {
      g.fillStyle = s.color; g.fillRect(lx, y - 2, 14, 3);
      g.fillStyle = "#1b1f24"; g.fillText(s.label, lx + 18, y);
    }
  }

  // The legend's entries in rows that fit the chart's width, [[x, y, series], ...]; the
  // plot's top margin makes room for the rows.
  legend(g) {
    g.font = "11px 'DejaVu Sans', sans-serif";
    const out = [], x0 = this.m.l + 4, right = this.w - this.m.r;
    let lx = x0, y = 10;
    for (const s of this.data.series) {
      const wd = 18 + g.measureText(s.label).width;
      if (lx > x0 && lx + wd > right) { lx = x0; y += 14; }
      out.push([lx, y, s]);
      lx += wd + 8;
    }
    this.m.t = y + 12;
    return out;
  }

  // ``text`` centred on (cx, cy) in lines of at most ``maxW`` pixels, broken between words.
  static message(g, text, cx, cy, maxW) {
    const lines = [];
    let line = "";
    for (const word of String(text).split(" ")) {
      const next = line ? line + " " + word : word;
      if (line && g.measureText(next).width > maxW) { lines.push(line); line = word; } else line = next;
    }
    if (line) lines.push(line);
    g.textAlign = "center"; g.textBaseline = "middle";
    lines.forEach((s, i) => g.fillText(s, cx, cy + (i - (lines.length - 1) / 2) * 17));
  }

  gapLimit() {
    const t = this.data.t;
    if (t.length < 3) return Infinity;
    const dt = [];
    for (let i = 1; i < t.length; i++) dt.push(t[i] - t[i - 1]);
    dt.sort((a, b) => a - b);
    return Math.max(3 * dt[dt.length >> 1], (this.data.x1 - this.data.x0) / 400);
  }

  // Runs of consecutive columns with values and no time gap: [[i0, i1], ...].
  runs(s, gap) {
    const out = [], t = this.data.t;
    let start = -1;
    for (let i = 0; i <= t.length; i++) {
      const ok = i < t.length && s.max[i] !== null && s.min[i] !== null;
      const broken = start >= 0 && (!ok || t[i] - t[i - 1] > gap);
      if (broken) { out.push([start, i - 1]); start = -1; }
      if (ok && start < 0) start = i;
    }
    return out;
  }

  series(g, s, gap) {
    const t = this.data.t;
    g.strokeStyle = s.color; g.lineWidth = 1.5; g.setLineDash(s.dash ? [6, 4] : []);
    for (const [i0, i1] of this.runs(s, gap)) {
      let band = false;
      for (let i = i0; i <= i1; i++) if (s.max[i] !== s.min[i]) { band = true; break; }
      if (band && s.mean) {  // the envelope shaded, the columns' mean as the line
        g.beginPath();
        for (let i = i0; i <= i1; i++) g.lineTo(this.xOf(t[i]), this.yOf(s.max[i]));
        for (let i = i1; i >= i0; i--) g.lineTo(this.xOf(t[i]), this.yOf(s.min[i]));
        g.closePath(); g.globalAlpha = 0.18; g.fillStyle = s.color; g.fill(); g.globalAlpha = 1;
        g.beginPath();
        for (let i = i0; i <= i1; i++) g.lineTo(this.xOf(t[i]), this.yOf(s.mean[i]));
        g.stroke();
        continue;
      }
      if (band) {
        g.beginPath();
        for (let i = i0; i <= i1; i++) g.lineTo(this.xOf(t[i]), this.yOf(s.max[i]));
        for (let i = i1; i >= i0; i--) g.lineTo(this.xOf(t[i]), this.yOf(s.min[i]));
        g.closePath(); g.globalAlpha = 0.35; g.fillStyle = s.color; g.fill(); g.globalAlpha = 1;
      }
      g.beginPath();
      for (let i = i0; i <= i1; i++) g.lineTo(this.xOf(t[i]), this.yOf(s.max[i]));
      if (i0 === i1) g.arc(this.xOf(t[i0]), this.yOf(s.max[i0]), 2, 0, 2 * Math.PI);
      g.stroke();
      if (band) {
        g.beginPath();
        for (let i = i0; i <= i1; i++) g.lineTo(this.xOf(t[i]), this.yOf(s.min[i]));
        g.stroke();
      }
    }
    g.setLineDash([]);
  }

  draw() {
    const dpr = window.devicePixelRatio || 1, c = this.canvas;
    this.w = c.clientWidth; this.h = c.clientHeight;
    if (!this.w || !this.h) return;
    c.width = Math.round(this.w * dpr); c.height = Math.round(this.h * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, this.w, this.h);
    if (!this.data) return;
    this.legend(g);  // the top margin first: the rows the legend takes
    this.yRange();
    this.axes(g);
    const { l, r, t, b } = this.m;
    g.save(); g.beginPath(); g.rect(l, t, this.w - l - r, this.h - t - b); g.clip();
    const band = this.data.band;
    if (band) {
      g.fillStyle = "rgba(245, 190, 40, 0.16)";
      g.fillRect(this.xOf(band[0]), t, this.xOf(band[1]) - this.xOf(band[0]), this.h - t - b);
    }
    const gap = this.gapLimit();
    for (const s of this.data.series) this.series(g, s, gap);
    if (!this.data.t.length && this.data.message) {  // nothing to draw: say why, in the plot
      g.fillStyle = "#5b6470"; g.font = "13px 'DejaVu Sans', sans-serif";
      VWChart.message(g, this.data.message, (l + this.w - r) / 2, (t + this.h - b) / 2, this.w - l - r - 16);
    }
    if (this.data.marks) {
      g.fillStyle = "#d0021b";
      this.data.marks.forEach((m, i) => { if (m) g.fillRect(this.xOf(this.data.t[i]) - 1, this.h - b - 6, 2, 5); });
    }
    if (this.drag && Math.abs(this.drag.x1 - this.drag.x0) > 2) {
      g.fillStyle = "rgba(21,101,192,0.15)";
      g.fillRect(Math.min(this.drag.x0, this.drag.x1), t, Math.abs(this.drag.x1 - this.drag.x0), this.h - t - b);
    }
    g.restore();
    this.box.dataset.drawn = String(this.data.t.length);
    this.box.dataset.span = String(this.data.x1 - this.data.x0);  // s shown (a zoom's test)
  }

  hover(e) {
    if (!this.data) return;
    const x = this.px(e);
    if (this.drag) { this.drag.x1 = x; this.draw(); }
    const t = this.data.t;
    if (!t.length || !this.readout) return;
    const at = this.tOf(x);
    let lo = 0, hi = t.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] < at) lo = mid; else hi = mid; }
    const i = Math.abs(t[lo] - at) < Math.abs(t[hi] - at) ? lo : hi;
    const vals = this.data.series.map((s) => s.label + " " + (s.min[i] === s.max[i] ? VW.num(s.max[i], 4)
      : VW.num(s.min[i], 3) + "\u2026" + VW.num(s.max[i], 3)));
    this.readout.textContent = VW.when(t[i]) + " \u00b7 " + vals.join(" \u00b7 ");
  }

  endDrag() {
    const d = this.drag;
    this.drag = null;
    if (!d || !this.data) return;
    this.draw();
    if (Math.abs(d.x1 - d.x0) > 5 && this.opts.onZoom) {
      const a = this.tOf(Math.min(d.x0, d.x1)), b = this.tOf(Math.max(d.x0, d.x1));
      this.opts.onZoom(Math.max(a, this.data.x0), Math.min(b, this.data.x1));
    }
  }
}

// A small chart on the canvas of its box, redrawn when the box changes size: what the
// signature and the bar chart share. begin() clears the canvas for the device's pixel
// ratio and returns the context, its size and the plot area, or null (nothing to draw).
class VWCanvasChart {
  constructor(box) {
    this.box = box;
    this.canvas = box.querySelector("canvas");
    this.readout = box.querySelector(".readout");
    this.data = null;
    this.m = { l: 56, r: 12, t: 22, b: 34 };
    new ResizeObserver(() => this.draw()).observe(box);
  }

  setData(data) { this.data = data; this.draw(); }

  begin() {
    const dpr = window.devicePixelRatio || 1, c = this.canvas;
    const W = c.clientWidth, H = c.clientHeight;
    if (!W || !H) return null;
    c.width = Math.round(W * dpr); c.height = Math.round(H * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, W, H);
    if (!this.data) return null;
    const { l, r, t, b } = this.m;
    return { g, W, H, d: this.data, l, r, t, b, w: W - l - r, h: H - t - b };
  }
}

// The signature: input (x) against position (y), drawn from the cells of a grid that the
// samples visit (the server's signature_cells), darker where the valve spent longer.
// data: {x: [...], y: [...], n: [...], x_range, y_range, cells, xLabel, yLabel, message}
class VWScatter extends VWCanvasChart {
  draw() {
    const p = this.begin();
    if (!p) return;
    const { g, W, H, d, l, r, t, b, w, h } = p;
    g.font = "11px 'DejaVu Sans', sans-serif"; g.fillStyle = "#5b6470"; g.strokeStyle = "#e3e7ec";
    if (!d.x.length || !d.x_range) {
      g.strokeStyle = "#9aa4af"; g.strokeRect(l + 0.5, t + 0.5, w - 1, h - 1);
      g.font = "13px 'DejaVu Sans', sans-serif";
      VWChart.message(g, d.message || "no samples in this span", l + w / 2, t + h / 2, w - 16);
      this.box.dataset.drawn = "0";
      return;
    }
    const [x0, x1] = d.x_range, [y0, y1] = d.y_range;
    const X = (v) => l + (v - x0) / (x1 - x0) * w, Y = (v) => t + (1 - (v - y0) / (y1 - y0)) * h;
    for (const [lo, hi, horiz] of [[x0, x1, false], [y0, y1, true]]) {
      const step = VWChart.niceStep(hi - lo, 5);
      g.textAlign = horiz ? "right" : "center"; g.textBaseline = horiz ? "middle" : "top";
      for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
        const p = Math.round(horiz ? Y(v) : X(v)) + 0.5;
        g.beginPath();
        if (horiz) { g.moveTo(l, p); g.lineTo(W - r, p); } else { g.moveTo(p, t); g.lineTo(p, H - b); }
        g.stroke();
        const text = Number(v.toPrecision(4)).toString();
        if (horiz) g.fillText(text, l - 5, p); else g.fillText(text, p, H - b + 4);
      }
    }
    g.strokeStyle = "#9aa4af"; g.strokeRect(l + 0.5, t + 0.5, w - 1, h - 1);
    g.textAlign = "center"; g.textBaseline = "bottom"; g.fillStyle = "#1b1f24";
    g.fillText(d.xLabel || "input", l + w / 2, H - 2);
    g.textAlign = "left"; g.textBaseline = "middle";
    g.fillText(d.yLabel || "position", l + 4, 10);
    const cw = Math.max(2, w / d.cells + 0.5), ch = Math.max(2, h / d.cells + 0.5);
    let top = 1;
    for (const n of d.n) if (n > top) top = n;
    const lt = Math.log(top + 1);
    g.fillStyle = "#1f5fbf";
    for (let i = 0; i < d.x.length; i++) {
      g.globalAlpha = 0.25 + 0.75 * Math.log(d.n[i] + 1) / lt;
      g.fillRect(X(d.x[i]) - cw / 2, Y(d.y[i]) - ch / 2, cw, ch);
    }
    g.globalAlpha = 1;
    this.box.dataset.drawn = String(d.x.length);
  }
}

// A bar chart of values over bands ({edges: [...], values: [...], xLabel, yLabel, unit}).
class VWBars extends VWCanvasChart {
  draw() {
    const p = this.begin();
    if (!p) return;
    const { g, W, H, d, l, r, t, b, w, h } = p;
    g.font = "11px 'DejaVu Sans', sans-serif"; g.fillStyle = "#5b6470";
    g.strokeStyle = "#9aa4af"; g.strokeRect(l + 0.5, t + 0.5, w - 1, h - 1);
    if (!d.values.length) {
      g.font = "13px 'DejaVu Sans', sans-serif";
      VWChart.message(g, d.message || "no samples in this span", l + w / 2, t + h / 2, w - 16);
      this.box.dataset.drawn = "0";
      return;
    }
    const top = Math.max(...d.values, 1e-9) * 1.08;
    const e0 = d.edges[0], e1 = d.edges[d.edges.length - 1];
    const X = (v) => l + (v - e0) / (e1 - e0) * w, Y = (v) => t + (1 - v / top) * h;
    const step = VWChart.niceStep(top, 4);
    g.strokeStyle = "#e3e7ec"; g.textAlign = "right"; g.textBaseline = "middle";
    for (let v = 0; v <= top; v += step) {
      const y = Math.round(Y(v)) + 0.5;
      g.beginPath(); g.moveTo(l, y); g.lineTo(W - r, y); g.stroke();
      g.fillText(Number(v.toPrecision(3)).toString(), l - 5, y);
    }
    g.fillStyle = "#7b3fb5";
    d.values.forEach((v, i) => {
      const xa = X(d.edges[i]) + 1, xb = X(d.edges[i + 1]) - 1;
      g.fillRect(xa, Y(v), Math.max(1, xb - xa), t + h - Y(v));
    });
    g.fillStyle = "#5b6470"; g.textAlign = "center"; g.textBaseline = "top";
    for (let i = 0; i < d.edges.length; i += Math.max(1, Math.round(d.edges.length / 6))) {
      g.fillText(Number(d.edges[i].toPrecision(3)).toString(), X(d.edges[i]), H - b + 4);
    }
    g.fillStyle = "#1b1f24"; g.textBaseline = "bottom";
    g.fillText(d.xLabel || "", l + w / 2, H - 2);
    g.textAlign = "left"; g.textBaseline = "middle";
    g.fillText(d.yLabel || "", l + 4, 10);
    this.box.dataset.drawn = String(d.values.length);
  }
}
