"use strict";
// The fleet page: a tile per valve in its NE 107 colour, symbol and name; filter, sort.
// It draws at once from the fleet it was rendered with, then follows the live updates.
(() => {
  const { el, getJSON, ago, num, live, message, plural, when, scoreWords, initial,
    SYMBOLS, SEVERITY, TAG_KEYS } = VW;
  // a batch result (not live data): the last window's time, its faulty windows and
  // diagnosis; live data with alarms: the time since the last window and the alarm
  const results = document.body.dataset.grows !== "1";
  const alarms = document.body.dataset.alarms === "1";
  const tiles = document.getElementById("tiles");
  const filter = document.getElementById("filter");
  const statusFilter = document.getElementById("status-filter");
  const sort = document.getElementById("sort");
  const counts = document.getElementById("counts");
  let valves = [];

  // the residual against its limit (or the score against its threshold)
  const ratio = (v) => {
    const w = v.last_window;
    if (w && w.residual_limit_pct) return w.residual_rms_pct / w.residual_limit_pct;
    return w && w.score !== null && w.threshold ? w.score / w.threshold : -Infinity;
  };
  const ORDER = {
    status: (a, b) => SEVERITY[a.status] - SEVERITY[b.status] || a.valve.localeCompare(b.valve),
    name: (a, b) => a.valve.localeCompare(b.valve),
    score: (a, b) => ratio(b) - ratio(a) || a.valve.localeCompare(b.valve),
    age: (a, b) => (b.age_s ?? Infinity) - (a.age_s ?? Infinity) || a.valve.localeCompare(b.valve),
  };

  // A label and its value; the value wraps rather than being cut, and says itself in full
  // on hover.
  function row(label, value, cls) {
    return el("div", { class: "row" }, el("span", { class: "k", text: label }),
      el("span", { class: "v" + (cls ? " " + cls : ""), text: value, title: value }));
  }

  function diagnosis(v) {
    const d = v.diagnosis;
    if (v.state === "failed") return "not scored";
    if (!d) return v.faulty ? "none" : "\u2013";
    const size = d.size === null ? "" : " " + num(d.size) + (d.unit ? " " + d.unit : "");
    return d.fault === "unknown" ? "unknown fault" : d.fault.replace(/_/g, " ") + size;
  }

  function tags(v) {
    const t = v.tags;
    if (!t) return null;
    const head = t.description || "";
    const rest = TAG_KEYS.filter((k) => k !== "description" && t[k]).map((k) => t[k]).join(" \u00b7 ");
    const text = [head, rest].filter(Boolean).join(" \u2014 ");
    return text ? el("div", { class: "tags", text, title: text }) : null;
  }

  function alarmText(v) {
    return v.alarm_state + (v.chattering ? " (chattering)" : "");
  }

  function tile(v) {
    const w = v.last_window;
    const over = w && w.score !== null && w.threshold !== null && w.score > w.threshold;
    const head = el("div", { class: "head st-" + v.status },
      el("span", { class: "sym", text: SYMBOLS[v.status] }),
      el("span", { class: "name", text: v.valve }),
      el("span", { class: "label", text: v.status_label, title: v.status_label }));
    const lines = [tags(v)];
    if (v.signal) {  // the signals are lost: say since when, and what lay beneath
      lines.push(el("div", { class: "signal", text: v.signal + " since " + when(v.last_sample_unix, true) }));
      if (v.beneath) {
        lines.push(el("div", { class: "beneath st-" + v.beneath.status, title: v.beneath.reasons.join("; ") },
          el("span", { class: "sym", text: SYMBOLS[v.beneath.status] }), " ",
          v.beneath.status_label + ": " + v.beneath.reasons.join("; ")));
      }
    }
    lines.push(el("div", { class: "score" + (over ? " over" : ""), text: w ? scoreWords(w) : "no window judged yet" }));
    if (w && w.verdict && w.verdict !== "normal" && w.verdict !== "faulty") {
      lines.push(row("verdict", w.verdict));
    }
    lines.push(results ? row("last window", w ? when(w.end_unix) : "none")
      : row("last window", ago(v.age_s) + (w ? " \u00b7 " + w.verdict : "")));
    if (results) lines.push(row("faulty windows", v.faulty === null ? "\u2013" : v.faulty + " of " + v.windows));
    lines.push(alarms ? row("alarm", alarmText(v), v.alarm_active ? "over" : null)
      : row("diagnosis", diagnosis(v), v.diagnosis ? "over" : null));
    if (alarms && v.alarm_cause) {  // the alarm in the valve's words, and what to do
      lines.push(el("div", { class: "cause", "data-field": "cause", text: v.alarm_cause, title: v.alarm_cause }));
      if (v.alarm_action) lines.push(row("action", v.alarm_action));
      if (v.alarm_onset) lines.push(row("onset", when(Date.parse(v.alarm_onset) / 1000)));
    }
    return el("a", {
      class: "tile", href: "/valves/" + encodeURIComponent(v.valve), "data-valve": v.valve,
      "data-status": v.status, title: v.reasons.join("; "),
    }, head, el("div", { class: "body" }, ...lines));
  }

  function matches(v, q) {
    if (!q) return true;
    const t = v.tags || {};
    return [v.valve, ...TAG_KEYS.map((k) => t[k] || "")].some((s) => s.toLowerCase().includes(q));
  }

  function render() {
    const q = filter.value.trim().toLowerCase();
    const st = statusFilter.value;
    const shown = valves.filter((v) => matches(v, q) && (!st || v.status === st));
    shown.sort(ORDER[sort.value] || ORDER.status);
    tiles.replaceChildren(...shown.map(tile));
    const by = {};
    for (const v of valves) by[v.status_label] = (by[v.status_label] || 0) + 1;
    const parts = Object.entries(by).map(([k, n]) => n + " " + k.toLowerCase());
    const lost = valves.filter((v) => v.signal).length;
    counts.textContent = shown.length + " of " + plural(valves.length, "valve") +
      (parts.length ? " \u00b7 " + parts.join(", ") : "") +
      (lost ? " \u00b7 " + plural(lost, "valve") + " without signals" : "");
    if (!valves.length) message(results ? "The results have no valves." : "The store has no valves yet.");
  }

  function show(d) {
    valves = d.valves;
    message("");
    render();
    if (!document.body.dataset.ready) {
      document.body.dataset.ready = "1";
      performance.mark("vw-first-render");
    }
  }

  for (const c of [filter, statusFilter, sort]) c.addEventListener("input", render);
  const first = initial("tiles");
  if (first) show(first);
  live(async () => show(await getJSON("/api/valves")));
})();
