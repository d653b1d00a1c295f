"use strict";
// The fleet page: a tile per valve in its NE 107 colour, symbol and name; filter, sort,
// and a refresh every poll-ms.
(() => {
  const { el, getJSON, ago, num, live, message, SYMBOLS, SEVERITY } = VW;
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

  const ratio = (v) => {
    const w = v.last_window;
    return w && w.score !== null && w.threshold ? w.score / w.threshold : -Infinity;
  };
  const ORDER = {
    status: (a, b) => SEVERITY[a.status] - SEVERITY[b.status] || a.valve.localeCompare(b.valve),
    name: (a, b) => a.valve.localeCompare(b.valve),
    score: (a, b) => ratio(b) - ratio(a) || a.valve.localeCompare(b.valve),
    age: (a, b) => (b.age_s ?? Infinity) - (a.age_s ?? Infinity) || a.valve.localeCompare(b.valve),
  };

  function row(label, value, cls) {
    return el("div", {}, el("span", { text: label }), el("span", { class: cls, text: value }));
  }

  function diagnosis(v) {
    const d = v.diagnosis;
    if (v.state === "failed") return "not scored";
    if (!d) return v.faulty ? "none" : "\u2013";
    const size = d.size === null ? "" : " " + num(d.size) + (d.unit ? " " + d.unit : "");
    return d.fault === "unknown" ? "unknown fault" : d.fault.replace(/_/g, " ") + size;
  }

  function tile(v) {
    const w = v.last_window;
    const over = w && w.score !== null && w.threshold !== null && w.score > w.threshold;
    const score = w ? num(w.score) + " / " + num(w.threshold) : "\u2013";
    const head = el("div", { class: "head st-" + v.status },
      el("span", { class: "sym", text: SYMBOLS[v.status] }),
      el("span", { class: "name", text: v.valve }),
      el("span", { class: "label", text: v.status_label }));
    const alarm = v.alarm_state + (v.chattering ? " (chattering)" : "");
    return el("a", {
      class: "tile", href: "/valves/" + encodeURIComponent(v.valve), "data-valve": v.valve,
      "data-status": v.status, title: v.reasons.join("; "),
    }, head, el("div", { class: "body" },
      row("score / threshold", score, over ? "over" : null),
      row("residual rms", w && w.residual_rms_pct !== null ? num(w.residual_rms_pct) + " %" : "\u2013"),
      results ? row("last window", w ? w.end_time.slice(0, 16).replace("T", " ") : "none")
        : row("last window", ago(v.age_s)),
      results ? row("faulty windows", v.faulty === null ? "\u2013" : v.faulty + " of " + v.windows) : null,
      alarms ? row("alarm", alarm) : row("diagnosis", diagnosis(v), v.diagnosis ? "over" : null)));
  }

  function render() {
    const q = filter.value.trim().toLowerCase();
    const st = statusFilter.value;
    const shown = valves.filter((v) => (!q || v.valve.toLowerCase().includes(q)) && (!st || v.status === st));
    shown.sort(ORDER[sort.value] || ORDER.status);
    tiles.replaceChildren(...shown.map(tile));
    const by = {};
    for (const v of valves) by[v.status_label] = (by[v.status_label] || 0) + 1;
    const parts = Object.entries(by).map(([k, n]) => n + " " + k.toLowerCase());
    counts.textContent = shown.length + " of " + valves.length + " valves" + (parts.length ? " \u00b7 " + parts.join(", ") : "");
    if (!valves.length) message(results ? "The results have no valves." : "The store has no valves yet.");
  }

  for (const c of [filter, statusFilter, sort]) c.addEventListener("input", render);
  live(async () => {
    const d = await getJSON("/api/valves");
    valves = d.valves;
    message("");
    render();
    if (!document.body.dataset.ready) {
      document.body.dataset.ready = "1";
      performance.mark("vw-first-render");
    }
  });
})();
