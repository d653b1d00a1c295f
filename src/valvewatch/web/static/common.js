"use strict";
// Shared by the dashboard's pages: JSON requests, alarm actions, the header's
// operator and token fields, and DOM building that puts text in with textContent only.
// The constants shared with the server (status symbols and order, trend spans, the most
// points a trend asks for, the alarm history's columns) come from the page's
// data-constants, which the server writes from its own definitions.
const VW = (() => {
  const body = document.body;
  const C = JSON.parse(body.dataset.constants);
  const { symbols: SYMBOLS, severity: SEVERITY, spans: SPANS, journal: JOURNAL } = C;
  const MAX_POINTS = C.max_points;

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
    const token = sessionStorage.getItem("vw-token");
    if (token) headers.Authorization = "Bearer " + token;
    const by = localStorage.getItem("vw-by") || "web";
    const url = "/api/alarms/" + encodeURIComponent(valve) + "/" + encodeURIComponent(act);
    const r = await fetch(url, { method: "POST", headers, body: JSON.stringify({ by, ...extra }) });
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

  function num(x, digits) {
    if (x === null || x === undefined) return "\u2013";
    return Number(x).toPrecision(digits || 3);
  }

  function session() {
    const box = document.getElementById("session");
    if (!box || body.dataset.page === "error") return;
    if (body.dataset.readOnly === "1") { box.append(el("span", { text: "read-only" })); return; }
    const by = el("input", { id: "operator", placeholder: "operator", value: localStorage.getItem("vw-by") || "" });
    by.addEventListener("change", () => localStorage.setItem("vw-by", by.value.trim()));
    box.append(el("label", {}, "by ", by));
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

  // Run fn now and whenever the server says the data changed (server-sent events from
  // /api/events; body.dataset.live says "sse" while the stream is open), but not more
  // often than every poll-ms: a lone change shows at once, a monitor committing all the
  // time costs no more than polling did. Without the stream (refused when too many are
  // open, or no EventSource) it polls every poll-ms. A slow refresh keeps the times
  // since the last window current meanwhile.
  function live(fn) {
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

  document.addEventListener("DOMContentLoaded", session);
  // The points a trend asks for: one per pixel column of a chart, within 50..MAX_POINTS.
  function points(chart) {
    return Math.max(50, Math.min(MAX_POINTS, Math.round((chart.canvas.clientWidth || 1074) - 74)));
  }

  return { el, badge, getJSON, action, ago, num, poll, live, message, points,
    SYMBOLS, SEVERITY, SPANS, JOURNAL, body };
})();
