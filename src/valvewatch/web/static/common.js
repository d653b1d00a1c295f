"use strict";
// Shared by the dashboard's pages: JSON requests, alarm actions, the header's session
// (the signed-in user, or the token field of a dashboard guarded by one token), and DOM
// building that puts text in with textContent only.
// The constants shared with the server (status symbols and order, trend spans, the most
// points a trend asks for, the alarm history's columns) come from the page's
// data-constants, which the server writes from its own definitions.
const VW = (() => {
  const body = document.body;
  const C = JSON.parse(body.dataset.constants);
  const { symbols: SYMBOLS, severity: SEVERITY, spans: SPANS, journal: JOURNAL } = C;
  const MAX_POINTS = C.max_points;
  const ACKABLE = C.ackable;
  const TAG_KEYS = C.tag_keys;
  // the zone times are shown in beside UTC: the configured one, else the browser's
  const TZ = body.dataset.tz || undefined;

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v === true ? "" : String(v));
    }
    for (const c of children) {
      if (c === null || c === undefined) continue;
      e.append(typeof c === "string" ? document.createTextNode(c) : c);
    }
    return e;
  }

  function badge(status, label) {
    return el("span", { class: "badge st-" + status, title: label },
      el("span", { class: "sym", text: SYMBOLS[status] || "" }), label);
  }

  async function getJSON(url) {
    const r = await fetch(url, { headers: { Accept: "application/json" } });
    let d;
    try { d = await r.json(); } catch (e) { throw new Error("HTTP " + r.status); }
    if (!r.ok) throw new Error(d.error || "HTTP " + r.status);
    return d;
  }

  async function action(valve, act, extra) {
    const headers = { "Content-Type": "application/json", Accept: "application/json" };
    // a signed-in user's credentials are the browser's (sent with every request); a
    // dashboard guarded by one token has it typed into the header
    const token = body.dataset.user ? null : sessionStorage.getItem("vw-token");
    if (token) headers.Authorization = "Bearer " + token;
    const url = "/api/alarms/" + encodeURIComponent(valve) + "/" + encodeURIComponent(act);
    const r = await fetch(url, { method: "POST", headers, body: JSON.stringify({ ...extra }) });
    const d = await r.json().catch(() => ({ error: "HTTP " + r.status }));
    if (!r.ok) throw new Error(d.error || "HTTP " + r.status);
    return d;
  }

  function ago(s) {
    if (s === null || s === undefined) return "never";
    if (s < 90) return Math.round(s) + " s ago";
    if (s < 5400) return Math.round(s / 60) + " min ago";
    if (s < 172800) return (s / 3600).toFixed(1) + " h ago";
    return Math.round(s / 86400) + " d ago";
  }

  // "1 alarm", "2 alarms"
  function plural(n, one, many) { return n + " " + (n === 1 ? one : (many || one + "s")); }

  const zoneFmt = (() => {
    try {
      return new Intl.DateTimeFormat("en-GB", { timeZone: TZ, year: "numeric", month: "2-digit",
        day: "2-digit", hour: "2-digit", minute: "2-digit", hourCycle: "h23", timeZoneName: "short" });
    } catch (e) { return null; }
  })();
  const isoMinute = (d) => d.toISOString().slice(0, 16).replace("T", " ");

  // A time (Unix s) in the shown zone beside UTC: "2026-12-15 13:02 CET (12:02 UTC)", or
  // "2026-12-15 12:02 UTC" where the zone is UTC; short: without the date when it is today.
  function when(t, short) {
    if (t === null || t === undefined || !isFinite(t)) return "\u2013";
    const d = new Date(t * 1000);
    const utc = isoMinute(d);
    const today = isoMinute(new Date()).slice(0, 10) === utc.slice(0, 10);
    if (!zoneFmt) return (short && today ? utc.slice(11) : utc) + " UTC";
    const p = Object.fromEntries(zoneFmt.formatToParts(d).map((x) => [x.type, x.value]));
    const local = p.year + "-" + p.month + "-" + p.day + " " + p.hour + ":" + p.minute;
    const zone = p.timeZoneName || "";
    if (local === utc && (zone === "UTC" || zone === "GMT")) return (short && today ? utc.slice(11) : utc) + " UTC";
    return (short && today && local.slice(0, 10) === utc.slice(0, 10) ? local.slice(11) : local) +
      " " + zone + " (" + utc.slice(11) + " UTC)";
  }

  // Rewrite every <time data-unix> under root in the shown zone (the server wrote UTC,
  // or the configured zone).
  function localTimes(root) {
    for (const e of (root || document).querySelectorAll("time[data-unix]")) {
      e.textContent = when(Number(e.dataset.unix));
      e.setAttribute("datetime", new Date(Number(e.dataset.unix) * 1000).toISOString());
    }
  }

  // A window's score in words: "residual 1.2 % of stroke against a limit of 2.0 %".
  function pct(x) { const v = Number(x); return v > 0 && v < 0.1 ? v.toPrecision(2) : v.toFixed(1); }
  function scoreWords(w) {
    if (!w) return "no window judged yet";
    const ok = (x) => x !== null && x !== undefined && isFinite(x);
    if (ok(w.residual_rms_pct) && ok(w.residual_limit_pct)) {
      return "residual " + pct(w.residual_rms_pct) + "\u00a0% of stroke against a limit of " + pct(w.residual_limit_pct) + "\u00a0%";
    }
    if (ok(w.residual_rms_pct)) return "residual " + pct(w.residual_rms_pct) + "\u00a0% of stroke";
    if (ok(w.score) && ok(w.threshold)) return "score " + num(w.score) + " against a threshold of " + num(w.threshold);
    return "no score";
  }

  // The JSON a page was rendered with (data-initial of the element), or null.
  function initial(id) {
    const e = document.getElementById(id);
    if (!e || !e.dataset.initial) return null;
    try { return JSON.parse(e.dataset.initial); } catch (err) { return null; }
  }

  function num(x, digits) {
    if (x === null || x === undefined) return "\u2013";
    return Number(x).toPrecision(digits || 3);
  }

  function session() {
    const box = document.getElementById("session");
    if (!box || body.dataset.page === "error") return;
    if (body.dataset.user) {
      box.append(el("span", { id: "user", text: body.dataset.user + " (" + body.dataset.role + ")" }));
      return;
    }
    if (body.dataset.readOnly === "1") { box.append(el("span", { text: "read-only" })); return; }
    if (body.dataset.tokenRequired === "1") {
      const tok = el("input", { id: "token", type: "password", placeholder: "token",
        value: sessionStorage.getItem("vw-token") || "" });
      tok.addEventListener("change", () => sessionStorage.setItem("vw-token", tok.value));
      box.append(el("label", {}, "token ", tok));
    }
  }

  function message(text, isError) {
    const m = document.getElementById("message");
    if (!m) return;
    m.hidden = !text;
    m.textContent = text || "";
    m.className = "message" + (isError ? " error" : "");
  }

  // Run fn now and then every poll-ms while the page is visible.
  function poll(fn) {
    const ms = Number(body.dataset.pollMs) || 5000;
    let timer = null;
    const tick = async () => {
      clearTimeout(timer);
      try { await fn(); } catch (e) { message(e.message, true); }
      timer = setTimeout(tick, ms);
    };
    document.addEventListener("visibilitychange", () => { if (!document.hidden) tick(); });
    tick();
  }

  // Run fn whenever the server says the data changed (server-sent events from
  // /api/events; body.dataset.live says "sse" while the stream is open), but not more
  // often than every poll-ms: a lone change shows at once, a monitor committing all the
  // time costs no more than polling did. Without the stream (refused when too many are
  // open, or no EventSource) it polls every poll-ms. A slow refresh keeps the times
  // since the last window current meanwhile. The page has drawn its first state from
  // what it was rendered with; the stream is opened only once the page has loaded, so
  // that a print or a screenshot never waits for a stream that does not end.
  function live(fn) {
    if (document.readyState !== "complete") {
      window.addEventListener("load", () => setTimeout(() => live(fn), 0), { once: true });
      return;
    }
    if (!window.EventSource) { poll(fn); return; }
    const ms = Number(body.dataset.pollMs) || 5000;
    let busy = false, again = false, polling = false, lastRun = 0, timer = null;
    const run = async () => {
      if (busy) { again = true; return; }
      busy = true;
      lastRun = Date.now();
      try { await fn(); } catch (e) { message(e.message, true); }
      busy = false;
      if (again) { again = false; kick(); }
    };
    const kick = () => {
      const wait = lastRun + ms - Date.now();
      if (wait <= 0) run();
      else if (!timer) timer = setTimeout(() => { timer = null; run(); }, wait);
    };
    const es = new EventSource("/api/events");
    es.addEventListener("hello", () => { body.dataset.live = "sse"; kick(); });
    es.addEventListener("change", kick);
    const fallBack = () => { if (!polling) { polling = true; body.dataset.live = "poll"; poll(fn); } };
    es.addEventListener("bye", () => { es.close(); fallBack(); });  // the server stops
    es.addEventListener("error", () => { if (es.readyState === EventSource.CLOSED) fallBack(); });
    setInterval(() => { if (body.dataset.live === "sse" && !document.hidden) kick(); }, 60000);
  }

  document.addEventListener("DOMContentLoaded", () => {
    session();
    localTimes();
    const p = document.getElementById("print");
    if (p) p.addEventListener("click", () => window.print());
  });
  // The points a trend asks for: one per pixel column of a chart, within 50..MAX_POINTS.
  function points(chart) {
    return Math.max(50, Math.min(MAX_POINTS, Math.round((chart.canvas.clientWidth || 1074) - 74)));
  }

  return { el, badge, getJSON, action, ago, num, poll, live, message, points, plural, when,
    localTimes, scoreWords, initial, SYMBOLS, SEVERITY, SPANS, JOURNAL, ACKABLE, TAG_KEYS, body };
})();
